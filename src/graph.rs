//! Connection graphs of snapshots, as DOT and SVG: the picture the thesis's Inventor plugin drew
//! with MSAGL (Fig. 7.1b, 7.8).
//!
//! Nodes are the snapshot's parts (the grounded one drawn double-bordered and filled), edges go
//! parent → child labelled with each relation's kind and offset. Layout and SVG come from
//! `layout-rs`, which also parses our DOT back, so a malformed DOT cannot be written.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use oxigraph::model::NamedNode;

use crate::error::{Error, Result};
use crate::store::rows::{boolean, number, solutions, text};
use crate::store::KnowledgeBase;

const NODES: &str = include_str!("../queries/graph/nodes.rq");
const EDGES: &str = include_str!("../queries/graph/edges.rq");

/// The connection graph of one snapshot.
#[derive(Debug, Clone, PartialEq)]
pub struct SnapshotGraph {
    /// 1-based snapshot index.
    pub index: usize,
    /// Snapshot name.
    pub name: String,
    /// The graph in Graphviz DOT.
    pub dot: String,
}

/// DOT string literal.
fn quoted(s: &str) -> String {
    let mut out = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// One DOT graph per snapshot of the assembly in `graph`.
pub fn snapshot_graphs(kb: &KnowledgeBase, graph: &NamedNode) -> Result<Vec<SnapshotGraph>> {
    struct Draft {
        name: String,
        nodes: Vec<(String, bool)>,
        edges: BTreeMap<(String, String), Vec<String>>,
        edge_order: Vec<(String, String)>,
    }
    let mut drafts: BTreeMap<usize, Draft> = BTreeMap::new();
    for row in solutions(kb.query_graph(NODES, graph)?)? {
        let index: usize = number(&row, "index")?;
        let d = drafts.entry(index).or_insert_with(|| Draft {
            name: String::new(),
            nodes: Vec::new(),
            edges: BTreeMap::new(),
            edge_order: Vec::new(),
        });
        d.name = text(&row, "snapshotName")?.to_string();
        d.nodes
            .push((text(&row, "part")?.to_string(), boolean(&row, "grounded")?));
    }
    for row in solutions(kb.query_graph(EDGES, graph)?)? {
        let index: usize = number(&row, "index")?;
        let Some(d) = drafts.get_mut(&index) else {
            continue;
        };
        let key = (
            text(&row, "parent")?.to_string(),
            text(&row, "child")?.to_string(),
        );
        let offset: f64 = number(&row, "offset")?;
        let kind = text(&row, "kind")?
            .trim_end_matches("Joint")
            .trim_end_matches("Constraint")
            .to_lowercase();
        let label = format!("{kind} {:.1} mm", offset * 1000.0);
        if !d.edges.contains_key(&key) {
            d.edge_order.push(key.clone());
        }
        d.edges.entry(key).or_default().push(label);
    }
    let mut out = Vec::new();
    for (index, d) in drafts {
        let mut dot = String::new();
        let _ = writeln!(
            dot,
            "digraph {} {{",
            quoted(&format!("snapshot {}", d.name))
        );
        let _ = writeln!(dot, "  node [shape=box];");
        for (part, grounded) in &d.nodes {
            if *grounded {
                let _ = writeln!(
                    dot,
                    "  {} [shape=doublecircle, style=filled, fillcolor=lightgrey];",
                    quoted(part)
                );
            } else {
                let _ = writeln!(dot, "  {};", quoted(part));
            }
        }
        for key in &d.edge_order {
            let labels = d.edges[key].join("\n");
            let _ = writeln!(
                dot,
                "  {} -> {} [label={}];",
                quoted(&key.0),
                quoted(&key.1),
                quoted(&labels)
            );
        }
        dot.push_str("}\n");
        out.push(SnapshotGraph {
            index,
            name: d.name,
            dot,
        });
    }
    Ok(out)
}

/// Lays out a DOT graph and renders it as SVG.
pub fn render_svg(dot: &str) -> Result<String> {
    use layout::backends::svg::SVGWriter;
    use layout::gv::{DotParser, GraphBuilder};
    let mut parser = DotParser::new(dot);
    let ast = parser
        .process()
        .map_err(|e| Error::Usage(format!("DOT does not parse: {e}")))?;
    // layout-rs is young; a panic in its layout must not take the command down.
    std::panic::catch_unwind(|| {
        let mut builder = GraphBuilder::new();
        builder.visit_graph(&ast);
        let mut vg = builder.get();
        let mut svg = SVGWriter::new();
        vg.do_it(false, false, false, &mut svg);
        svg.finalize()
    })
    .map_err(|_| {
        Error::Usage("the graph layout failed (layout-rs); the DOT file is still written".into())
    })
}
