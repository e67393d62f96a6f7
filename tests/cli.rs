//! The `flexasm` binary as a user runs it.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn flexasm(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_flexasm"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("the binary runs")
}

fn text(o: &Output) -> (String, String) {
    (
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("flexasm-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

const SWITCH: &str = "fixtures/thesis/switch.json";
const BDU: &str = "fixtures/thesis/bdu.json";

#[test]
fn every_command_has_help() {
    for cmd in [
        "import",
        "export",
        "query",
        "validate",
        "lint",
        "plan",
        "check",
        "interpret",
        "graph",
        "run",
        "ontology",
    ] {
        let o = flexasm(&[cmd, "--help"]);
        let (out, _) = text(&o);
        assert!(o.status.success(), "{cmd} --help failed");
        assert!(out.contains("Usage: flexasm"), "{cmd} --help: {out}");
    }
    let o = flexasm(&["--help"]);
    assert!(text(&o).0.contains("Commands:"));
}

#[test]
fn validate_reports_ok_and_errors_with_exit_codes() {
    let o = flexasm(&["validate", SWITCH, BDU]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{out}{err}");
    assert!(out.contains("switch.json: ok"), "{out}");
    let dir = tmp("validate");
    let bad = dir.join("bad.json");
    let doc = std::fs::read_to_string(SWITCH).unwrap().replacen(
        "\"grounded\": true",
        "\"grounded\": false",
        1,
    );
    std::fs::write(&bad, doc).unwrap();
    let o = flexasm(&["validate", SWITCH, bad.to_str().unwrap()]);
    let (out, err) = text(&o);
    assert_eq!(o.status.code(), Some(1), "{out}{err}");
    assert!(
        err.contains("bad.json") && err.contains("no grounded part"),
        "{err}"
    );
    assert!(err.contains("1 of 2 inputs invalid"), "{err}");
}

#[test]
fn export_writes_owl_turtle_and_a_protege_catalog() {
    let dir = tmp("export");
    let owl = dir.join("switch.owl");
    let o = flexasm(&["export", SWITCH, "-o", owl.to_str().unwrap(), "--catalog"]);
    assert!(o.status.success(), "{:?}", text(&o));
    let body = std::fs::read_to_string(&owl).unwrap();
    assert!(body.starts_with("<?xml"), "not RDF/XML");
    assert!(
        body.contains("owl:imports"),
        "individual exports import the schema"
    );
    let catalog = std::fs::read_to_string(dir.join("catalog-v001.xml")).unwrap();
    assert!(
        catalog.contains("uri=\"assembly_base.owl\"")
            && catalog.contains("https://flexasm.org/ontology/assembly_base")
    );
    assert!(dir.join("assembly_base.owl").is_file());
    let o = flexasm(&["export", SWITCH, "-f", "turtle", "--standalone"]);
    let (out, _) = text(&o);
    assert!(out.contains("@prefix fa:") && !out.contains("owl:imports"));
    assert!(
        out.contains("owl:AllDisjointClasses"),
        "standalone carries the schema axioms"
    );
}

#[test]
fn query_in_every_output_format() {
    let q = "SELECT ?name WHERE { GRAPH ?g { ?p a fa:Part ; rdfs:label ?name } } ORDER BY ?name";
    let cases = [
        ("table", "name\n----"),
        ("csv", "name\r\n"),
        ("tsv", "?name\n"),
        ("json", "\"vars\":[\"name\"]"),
        ("xml", "<variable name=\"name\"/>"),
    ];
    for (format, needle) in cases {
        let o = flexasm(&["query", q, SWITCH, "-f", format]);
        let (out, err) = text(&o);
        assert!(o.status.success(), "{format}: {err}");
        assert!(out.contains(needle), "{format}: {out}");
        assert!(out.contains("Case:1"), "{format}: {out}");
    }
    let o = flexasm(&[
        "query",
        "queries/assembly_summary.rq",
        SWITCH,
        BDU,
        "--assembly",
        "switch",
        "-f",
        "csv",
    ]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert_eq!(
        out, "parts,relations,snapshots\r\n3,2,1\r\n",
        "the switch has 3 parts, 2 relations"
    );
    let o = flexasm(&[
        "query",
        "SELECT (COUNT(?p) AS ?n) { ?p a fa:Part }",
        SWITCH,
        BDU,
        "-f",
        "csv",
    ]);
    let (out, _) = text(&o);
    assert!(
        !out.contains("n\r\n3\r\n"),
        "the union default graph sees both assemblies: {out}"
    );
    let o = flexasm(&[
        "query",
        "SELECT ?x { ?x ?y ?z }",
        SWITCH,
        "--assembly",
        "nonesuch",
    ]);
    assert!(!o.status.success() && text(&o).1.contains("no assembly `nonesuch`"));
    let o = flexasm(&["query", "SELEKT nothing", SWITCH]);
    let (_, err) = text(&o);
    assert!(!o.status.success() && err.contains("SPARQL"), "{err}");
}

#[test]
fn run_batch_completes_others_when_one_fails() {
    let dir = tmp("run");
    let inputs = dir.join("in");
    std::fs::create_dir_all(&inputs).unwrap();
    std::fs::copy(SWITCH, inputs.join("a_switch.json")).unwrap();
    std::fs::copy(BDU, inputs.join("b_bdu.json")).unwrap();
    std::fs::write(inputs.join("c_broken.json"), "{ not json").unwrap();
    let out_dir = dir.join("out");
    let o = flexasm(&[
        "run",
        inputs.to_str().unwrap(),
        "--jobs",
        "2",
        "-q",
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    let (out, err) = text(&o);
    assert_eq!(o.status.code(), Some(1), "{out}{err}");
    assert!(
        out.contains("FAILED") && out.contains("2 inputs ok, 1 failed"),
        "{out}"
    );
    assert!(err.contains("c_broken.json"), "{err}");
    assert!(out_dir.join("switch.owl").is_file() && out_dir.join("bdu.owl").is_file());
    assert!(out_dir.join("catalog-v001.xml").is_file());
    let ok = flexasm(&["run", SWITCH, "-q", "--out", out_dir.to_str().unwrap()]);
    assert!(ok.status.success(), "{:?}", text(&ok));
}

#[test]
fn import_prints_a_summary_and_refuses_unknown_kinds() {
    let o = flexasm(&["import", SWITCH, BDU]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(
        out.contains("switch") && out.contains("bdu") && out.contains("snapshots"),
        "{out}"
    );
    let o = flexasm(&["import", "Cargo.toml"]);
    let (_, err) = text(&o);
    assert!(
        !o.status.success() && err.contains("unknown input kind"),
        "{err}"
    );
}

#[test]
fn ontology_command_prints_the_committed_turtle() {
    let o = flexasm(&["ontology", "-f", "turtle"]);
    let committed = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("ontologies/assembly_base.ttl"),
    )
    .unwrap();
    assert_eq!(text(&o).0, committed);
}

#[cfg(not(feature = "rocksdb"))]
#[test]
fn store_dir_without_the_feature_says_how_to_get_it() {
    let o = flexasm(&["--store", "/tmp/x", "import", SWITCH]);
    let (_, err) = text(&o);
    assert!(
        !o.status.success() && err.contains("--features rocksdb"),
        "{err}"
    );
}

#[test]
fn plan_prints_the_bdu_table_in_three_formats() {
    let o = flexasm(&["plan", BDU]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    let lines: Vec<&str> = out.lines().collect();
    assert!(
        lines[0].starts_with("#") && lines[0].contains("Parent") && lines[0].contains("snapshot"),
        "{out}"
    );
    assert_eq!(lines.len(), 2 + 46, "header, rule and 46 actions");
    assert!(
        lines[47].starts_with("46") && lines[47].contains("M4x10p3:1"),
        "{}",
        lines[47]
    );
    let o = flexasm(&["plan", SWITCH, "-f", "csv"]);
    assert_eq!(text(&o).0, "#,Parent,Child,undo,presat,screw,snapshot\n1,Case:1,Baton:1,no,no,no,1\n2,Baton:1,Pin:1,no,no,no,1\n");
    let o = flexasm(&["plan", SWITCH, "-f", "json"]);
    let v: serde_json::Value = serde_json::from_str(&text(&o).0).unwrap();
    assert_eq!(v[1]["child"], "Pin:1");
    assert_eq!(v[1]["undo"], false);
}

#[test]
fn graph_writes_dot_and_svg_per_snapshot() {
    let dir = tmp("graph");
    let o = flexasm(&["graph", BDU, "-o", dir.to_str().unwrap()]);
    assert!(o.status.success(), "{:?}", text(&o));
    for k in 1..=4 {
        let dot = std::fs::read_to_string(dir.join(format!("bdu-snapshot-{k}.dot"))).unwrap();
        assert!(
            dot.contains("\"01-BASE:1\" [shape=doublecircle"),
            "grounded part marked"
        );
        let svg = std::fs::read_to_string(dir.join(format!("bdu-snapshot-{k}.svg"))).unwrap();
        assert!(svg.contains("<svg") && svg.contains("01-BASE:1"));
    }
    let dot3 = std::fs::read_to_string(dir.join("bdu-snapshot-3.dot")).unwrap();
    assert!(
        dot3.contains("\"MBRAC60-2-10_p1:1\" -> \"MBT4-400:1\""),
        "belt edge in snapshot 3"
    );
    assert!(dot3.contains("mm\"]"), "offsets on edges");
}

#[test]
fn interpret_prints_the_skill_table_and_refuses_what_one_arm_cannot_do() {
    let o = flexasm(&["interpret", SWITCH, "-f", "csv"]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert_eq!(
        out,
        std::fs::read_to_string("fixtures/thesis/expected/switch.skills.csv").unwrap()
    );
    let o = flexasm(&["interpret", BDU]);
    let (out, _) = text(&o);
    assert_eq!(out.lines().count(), 2 + 89);
    let o = flexasm(&["interpret", "fixtures/thesis/perfume.json", "--arms", "1"]);
    let (_, err) = text(&o);
    assert!(
        !o.status.success() && err.contains("action 1 (Straw:1 → Spring:1)"),
        "{err}"
    );
}

#[test]
fn check_reports_feasibility_orders_and_refuses_graphs() {
    let board = "fixtures/o2ac/peg_board";
    let o = flexasm(&["check", board]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{out}{err}");
    assert!(out.contains("peg_board: 2 actions, 0 blocked"), "{out}");
    let o = flexasm(&["check", board, "-f", "json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("JSON report");
    assert_eq!(v["actions"][0]["verdict"]["verdict"], "free");
    // The cap before the peg it sits on: the planner's order reversed is still swept.
    let o = flexasm(&["check", board, "--order", "cap:1,peg:1"]);
    let (out, _) = text(&o);
    assert!(
        out.lines().nth(2).is_some_and(|l| l.contains("cap:1")),
        "{out}"
    );
    let o = flexasm(&["check", board, "--order", "lid:1"]);
    assert!(!o.status.success());
    assert!(text(&o).1.contains("no part `lid:1`"));
    let o = flexasm(&["check", board, "--clearance=-1"]);
    assert!(text(&o).1.contains("--clearance"));
    let o = flexasm(&["check", board, "--compare-contacts"]);
    assert!(text(&o).0.contains("only bounding-box"), "{}", text(&o).0);
    let d = tmp("check-owl");
    let owl = d.join("board.owl");
    let o = flexasm(&["export", board, "-o", owl.to_str().unwrap()]);
    assert!(o.status.success());
    let o = flexasm(&["check", owl.to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(text(&o).1.contains("needs the meshes"));
}
