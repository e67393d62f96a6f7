//! One fixture per modelling rule (`fixtures/lint/<code>-*.json`): the linter reports the rule,
//! errors make the import fail with the rule's code, warnings do not block.

use std::path::{Path, PathBuf};

use flexasm::import::{import_path, lint_document};
use flexasm::lint::{self, Severity};
use flexasm::KnowledgeBase;

fn lint_fixtures() -> Vec<(String, PathBuf)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/lint");
    let mut out: Vec<(String, PathBuf)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .map(|p| (p.file_name().unwrap().to_string_lossy()[..4].to_string(), p))
        .collect();
    out.sort();
    out
}

/// Rules checked while resolving the document (they are errors there, with the code).
const RESOLVE_RULES: [&str; 3] = [lint::GROUNDED, lint::RELATION_TYPE, lint::SUFFIX];
const ERROR_RULES: [&str; 4] = [
    lint::GROUNDED_IS_PARENT,
    lint::ONE_CONNECTION,
    lint::REACHABLE,
    lint::NO_CYCLE,
];

#[test]
fn every_rule_has_a_failing_fixture() {
    let codes: Vec<String> = lint_fixtures().into_iter().map(|(c, _)| c).collect();
    for n in 1..=13 {
        let code = format!("L{n:03}");
        assert!(
            codes.contains(&code),
            "fixtures/lint has no fixture for {code}"
        );
    }
}

#[test]
fn each_fixture_breaks_its_rule_with_a_clear_message() {
    for (code, path) in lint_fixtures() {
        let kb = KnowledgeBase::new().unwrap();
        let imported = import_path(&kb, &path, false);
        match lint_document(&path) {
            Err(e) => {
                // Rejected while resolving: only the field-level rules do that.
                let msg = e.to_string();
                assert!(
                    RESOLVE_RULES.contains(&code.as_str()),
                    "{}: {msg}",
                    path.display()
                );
                assert!(
                    msg.contains(&format!("[{code}]")),
                    "{}: {msg}",
                    path.display()
                );
                assert!(imported.is_err());
            }
            Ok((_, _, findings)) => {
                let hit = findings.iter().find(|f| f.code == code).unwrap_or_else(|| {
                    panic!("{}: {code} not reported: {findings:?}", path.display())
                });
                assert!(!hit.involved.is_empty() && !hit.fix.is_empty() && !hit.message.is_empty());
                if ERROR_RULES.contains(&code.as_str()) {
                    assert_eq!(hit.severity, Severity::Error, "{}", path.display());
                    let e = imported.expect_err("errors block the import").to_string();
                    assert!(e.contains(&format!("[{code}]")), "{}: {e}", path.display());
                    assert!(kb.assemblies().unwrap().is_empty(), "nothing written");
                } else {
                    assert_eq!(hit.severity, Severity::Warning, "{}", path.display());
                    imported.unwrap_or_else(|e| {
                        panic!("{}: warnings must not block: {e}", path.display())
                    });
                }
            }
        }
    }
}

#[test]
fn the_thesis_fixtures_have_no_rule_errors() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/thesis");
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|e| e == "json") {
            let (_, _, findings) = lint_document(&p).unwrap();
            let errors: Vec<_> = lint::errors(&findings).collect();
            assert!(errors.is_empty(), "{}: {errors:?}", p.display());
        }
    }
}
