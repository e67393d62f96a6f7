//! Deterministic IRIs for imported individuals.
//!
//! Every individual's IRI follows from the assembly name and the human names in the document,
//! so importing the same document twice, on any machine, mints the same IRIs.

use oxigraph::model::NamedNode;

use crate::vocab::DATA_NS;

/// Percent-encodes a name for one IRI path segment (keeps unreserved characters, `:` and `@`).
pub fn encode_segment(name: &str) -> String {
    let mut out = String::with_capacity(name.len());
    for b in name.bytes() {
        let keep = b.is_ascii_alphanumeric() || b"-._~:@".contains(&b);
        if keep {
            out.push(b as char);
        } else {
            out.push_str(&format!("%{b:02X}"));
        }
    }
    out
}

/// The IRIs of one assembly's graph and individuals.
#[derive(Debug, Clone)]
pub struct AssemblyIris {
    base: String,
}

impl AssemblyIris {
    /// IRIs for the assembly called `name`.
    pub fn new(name: &str) -> Self {
        AssemblyIris {
            base: format!("{DATA_NS}{}", encode_segment(name)),
        }
    }

    /// The IRIs of the assembly whose graph is `graph`, if it is one of ours.
    pub fn from_graph(graph: &str) -> Option<Self> {
        let rest = graph.strip_prefix(DATA_NS)?;
        (!rest.is_empty() && !rest.contains('/')).then(|| AssemblyIris {
            base: graph.to_string(),
        })
    }

    fn node(&self, path: &str) -> NamedNode {
        NamedNode::new_unchecked(format!("{}/{path}", self.base))
    }

    /// The named graph holding the assembly; also the IRI of its exported ontology.
    pub fn graph(&self) -> NamedNode {
        NamedNode::new_unchecked(self.base.clone())
    }

    /// The `fa:Assembly` individual.
    pub fn assembly(&self) -> NamedNode {
        self.node("assembly")
    }

    /// A part.
    pub fn part(&self, name: &str) -> NamedNode {
        self.node(&format!("part/{}", encode_segment(name)))
    }

    /// A relation.
    pub fn relation(&self, name: &str) -> NamedNode {
        self.node(&format!("relation/{}", encode_segment(name)))
    }

    /// The snapshot with 1-based `index`.
    pub fn snapshot(&self, index: usize) -> NamedNode {
        self.node(&format!("snapshot/{index}"))
    }

    /// The connection parent → child in snapshot `index`.
    pub fn connection(&self, index: usize, parent: &str, child: &str) -> NamedNode {
        self.node(&format!(
            "snapshot/{index}/connection/{}--{}",
            encode_segment(parent),
            encode_segment(child)
        ))
    }

    /// The contact between two parts in snapshot `index`.
    pub fn contact(&self, index: usize, a: &str, b: &str) -> NamedNode {
        self.node(&format!(
            "snapshot/{index}/contact/{}--{}",
            encode_segment(a),
            encode_segment(b)
        ))
    }

    /// The plan of the assembly.
    pub fn plan(&self) -> NamedNode {
        self.node("plan")
    }

    /// Action `index` (1-based) of the plan.
    pub fn action(&self, index: usize) -> NamedNode {
        self.node(&format!("plan/action/{index}"))
    }
}

/// A sub-individual of `owner`, such as its pose: `owner/suffix`.
pub fn child_of(owner: &NamedNode, suffix: &str) -> NamedNode {
    NamedNode::new_unchecked(format!("{}/{suffix}", owner.as_str()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_become_stable_segments() {
        assert_eq!(encode_segment("SCB4-10:3"), "SCB4-10:3");
        assert_eq!(encode_segment("Inner assembly:1"), "Inner%20assembly:1");
        assert_eq!(encode_segment("a/b#c"), "a%2Fb%23c");
        let iris = AssemblyIris::new("bdu");
        assert_eq!(
            iris.part("01-BASE:1").as_str(),
            "https://flexasm.org/kb/bdu/part/01-BASE:1"
        );
        assert!(AssemblyIris::from_graph("https://flexasm.org/kb/bdu").is_some());
        assert!(AssemblyIris::from_graph("https://flexasm.org/kb/bdu/part").is_none());
    }
}
