//! Bad input to the HTTP API: every kind answered 4xx with problem+json naming the place and
//! the fix, nothing written, and the server serving on afterwards; the query timeout, the job
//! limit and failing backends.

mod common;

use std::sync::Arc;
use std::time::{Duration, Instant};

use common::server::{encode, fixture, with_token, Server, AUTH};
use flexasm::api::{Backends, Config};
use flexasm::backend::{Command, ExecutionBackend, Failure, Observation, Scene, SymbolicBackend};

const ASK: &str = "ASK { ?s ?p ?o }";

#[test]
fn bad_requests_of_every_kind_are_problems_and_the_server_keeps_serving() {
    let s = Server::start(Config {
        body_limit: 64 * 1024,
        ..with_token()
    });
    s.import("thesis/bdu.json");
    s.import("thesis/switch.json");
    assert_eq!(
        s.call("POST", "/assemblies/switch/plan", &[], None).status,
        200
    );
    let before = s.quads();
    let bdu = std::fs::read(fixture("thesis/bdu.json")).unwrap();
    let switch_owl = s.get("/assemblies/switch.owl").body;
    let ttl = ("Content-Type", "text/turtle");
    let json = ("Content-Type", "application/json");
    type Case<'a> = (
        &'a str,
        String,
        Vec<(&'a str, &'a str)>,
        Option<Vec<u8>>,
        u16,
        &'a str,
    );
    let cases: Vec<Case> = vec![
        ("GET", "/nope".into(), vec![], None, 404, "unknown-route"),
        (
            "DELETE",
            "/health".into(),
            vec![],
            None,
            405,
            "method-not-allowed",
        ),
        (
            "POST",
            "/assemblies".into(),
            vec![json],
            Some(vec![b' '; 100 * 1024]),
            413,
            "body-too-large",
        ),
        (
            "POST",
            "/assemblies".into(),
            vec![("Content-Type", "application/pdf")],
            Some(bdu.clone()),
            415,
            "unsupported-media-type",
        ),
        (
            "POST",
            "/sparql".into(),
            vec![("Content-Type", "text/html")],
            Some(ASK.into()),
            415,
            "unsupported-media-type",
        ),
        (
            "GET",
            format!("/sparql?query={}", encode(ASK)),
            vec![("Accept", "image/png")],
            None,
            406,
            "not-acceptable",
        ),
        (
            "GET",
            format!("/store?graph={}", encode("https://flexasm.org/kb/bdu")),
            vec![("Accept", "application/ld+json")],
            None,
            406,
            "not-acceptable",
        ),
        ("GET", "/sparql".into(), vec![], None, 400, "bad-parameter"),
        (
            "GET",
            "/sparql?query=SELEC".into(),
            vec![],
            None,
            400,
            "sparql",
        ),
        (
            "POST",
            "/sparql".into(),
            vec![("Content-Type", "application/sparql-query")],
            Some(b"SELECT ?x WHERE { ?x".to_vec()),
            400,
            "sparql",
        ),
        (
            "POST",
            "/update".into(),
            vec![("Content-Type", "application/sparql-update")],
            Some(b"CLEAR ALL".to_vec()),
            403,
            "missing-token",
        ),
        (
            "POST",
            "/update".into(),
            vec![
                ("Content-Type", "application/sparql-update"),
                ("Authorization", "Bearer wrong"),
            ],
            Some(b"CLEAR ALL".to_vec()),
            403,
            "bad-token",
        ),
        (
            "POST",
            "/update".into(),
            vec![("Content-Type", "application/sparql-update"), AUTH],
            Some(b"CLEAR ALL;;".to_vec()),
            400,
            "sparql",
        ),
        (
            "GET",
            "/store?graph=not%20an%20iri".into(),
            vec![],
            None,
            400,
            "bad-graph-iri",
        ),
        ("GET", "/store".into(), vec![], None, 400, "bad-parameter"),
        (
            "GET",
            "/store?default&graph=http://example.org/g".into(),
            vec![],
            None,
            400,
            "bad-parameter",
        ),
        (
            "GET",
            format!("/store?graph={}", encode("http://example.org/absent")),
            vec![],
            None,
            404,
            "unknown-graph",
        ),
        (
            "PUT",
            "/store?graph=http://example.org/g".into(),
            vec![ttl, AUTH],
            Some(b"<http://a> <http://b> .".to_vec()),
            400,
            "rdf-syntax",
        ),
        (
            "PUT",
            "/store?graph=http://example.org/g".into(),
            vec![ttl],
            Some(b"<http://a> <http://b> <http://c> .".to_vec()),
            403,
            "missing-token",
        ),
        (
            "PUT",
            format!(
                "/store?graph={}",
                encode("https://flexasm.org/ontology/assembly_base")
            ),
            vec![ttl, AUTH],
            Some(b"<http://a> <http://b> <http://c> .".to_vec()),
            403,
            "read-only-graph",
        ),
        (
            "PUT",
            format!("/store?graph={}", encode("https://flexasm.org/kb/other")),
            vec![("Content-Type", "application/rdf+xml"), AUTH],
            Some(switch_owl),
            422,
            "invalid-document",
        ),
        (
            "POST",
            "/assemblies".into(),
            vec![json],
            Some(b"{\"flexasm\": \"assembly/1\", \"name\": 3}".to_vec()),
            422,
            "invalid-document",
        ),
        (
            "POST",
            "/assemblies".into(),
            vec![json],
            Some(vec![0xff, 0xfe, b'{']),
            400,
            "bad-body",
        ),
        (
            "POST",
            "/assemblies".into(),
            vec![ttl],
            Some(b"<http://a> <http://b> <http://c> .".to_vec()),
            422,
            "invalid-document",
        ),
        (
            "POST",
            "/assemblies".into(),
            vec![json],
            Some(bdu.clone()),
            409,
            "duplicate-assembly",
        ),
        (
            "POST",
            "/assemblies?replace=true".into(),
            vec![json],
            Some(bdu.clone()),
            403,
            "missing-token",
        ),
        (
            "POST",
            "/assemblies?replace=perhaps".into(),
            vec![json],
            Some(bdu),
            400,
            "bad-parameter",
        ),
        (
            "GET",
            "/assemblies/nope".into(),
            vec![],
            None,
            404,
            "unknown-assembly",
        ),
        (
            "GET",
            "/assemblies/nope.owl".into(),
            vec![],
            None,
            404,
            "unknown-assembly",
        ),
        (
            "GET",
            "/assemblies/%FF".into(),
            vec![],
            None,
            400,
            "bad-parameter",
        ),
        (
            "POST",
            "/assemblies/nope/plan".into(),
            vec![],
            None,
            404,
            "unknown-assembly",
        ),
        (
            "GET",
            "/assemblies/bdu/plan".into(),
            vec![],
            None,
            409,
            "not-planned",
        ),
        (
            "POST",
            "/assemblies/bdu/interpret".into(),
            vec![],
            None,
            409,
            "not-planned",
        ),
        (
            "POST",
            "/assemblies/switch/interpret?arms=0".into(),
            vec![],
            None,
            400,
            "bad-parameter",
        ),
        (
            "POST",
            "/assemblies/switch/interpret?arms=two".into(),
            vec![],
            None,
            400,
            "bad-parameter",
        ),
        (
            "POST",
            "/assemblies/switch/execute".into(),
            vec![],
            None,
            409,
            "not-interpreted",
        ),
        (
            "POST",
            "/assemblies/switch/execute?backend=rapier".into(),
            vec![],
            None,
            400,
            "unknown-backend",
        ),
        ("GET", "/jobs/999".into(), vec![], None, 404, "unknown-job"),
        ("GET", "/jobs/abc".into(), vec![], None, 404, "unknown-job"),
        (
            "GET",
            "/events?since=yesterday".into(),
            vec![],
            None,
            400,
            "bad-parameter",
        ),
    ];
    let mut kinds = std::collections::BTreeSet::new();
    let n = cases.len();
    for (method, path, headers, body, status, slug) in cases {
        let a = s.call(method, &path, &headers, body);
        let p = std::panic::catch_unwind(|| a.problem(status, slug))
            .unwrap_or_else(|_| panic!("{method} {path}: got {} {}", a.status, a.text()));
        assert!(p["detail"].is_string());
        kinds.insert(slug);
    }
    assert!(kinds.len() >= 15, "{} kinds: {kinds:?}", kinds.len());
    eprintln!(
        "{n} bad requests of {} kinds answered as problems",
        kinds.len()
    );
    assert_eq!(s.quads(), before, "no refused request wrote anything");
    // Still serving, reads and writes alike.
    assert_eq!(s.get("/health").json()["status"], "ok");
    assert!(!s.select("SELECT ?p WHERE { ?p a fa:Part }").is_empty());
    assert_eq!(
        s.call("POST", "/assemblies/bdu/plan", &[], None).status,
        200
    );
}

#[test]
fn a_failed_import_leaves_the_store_unchanged_and_says_where_and_how() {
    let s = Server::start(Config::default());
    s.import("thesis/switch.json");
    let (quads, assemblies) = (s.quads(), s.get("/assemblies").json());
    // A modelling-rule error (two grounded parts): every problem with its rule and fix.
    let a = s.post(
        "/assemblies",
        "application/json",
        std::fs::read(fixture("lint/L001-two-grounded.json")).unwrap(),
    );
    let p = a.problem(422, "invalid-document");
    let problems = p["problems"].as_array().unwrap();
    assert!(problems.iter().any(|x| x["code"] == "L001"), "{p}");
    assert!(problems
        .iter()
        .all(|x| !x["fix"].as_str().unwrap().is_empty()));
    // A type error deep in the document: the JSON path is named.
    let mut doc: serde_json::Value =
        serde_json::from_slice(&std::fs::read(fixture("thesis/perfume.json")).unwrap()).unwrap();
    doc["parts"][1]["pose"]["position"] = serde_json::json!("up");
    let a = s.post("/assemblies", "application/json", doc.to_string());
    let p = a.problem(422, "invalid-document");
    assert!(
        p["problems"][0]["path"]
            .as_str()
            .unwrap()
            .starts_with("parts[1].pose"),
        "{p}"
    );
    assert_eq!(s.quads(), quads);
    assert_eq!(s.get("/assemblies").json(), assemblies);
    assert_eq!(
        s.get("/health").json()["revision"],
        1,
        "only the first import"
    );
}

#[test]
fn a_query_past_the_timeout_is_cancelled_with_503() {
    let s = Server::start(Config {
        query_timeout: Duration::from_millis(300),
        ..Config::default()
    });
    // The schema graph cubed: far beyond 0.3 s.
    let slow = "SELECT (COUNT(*) AS ?n) WHERE { ?a ?b ?c . ?d ?e ?f . ?g ?h ?i }";
    let t = Instant::now();
    let a = s.get(&format!("/sparql?query={}", encode(slow)));
    a.problem(503, "query-timeout");
    assert!(t.elapsed() < Duration::from_secs(10));
    assert_eq!(a.headers["retry-after"], "1");
    let ok = s.get_as(
        &format!("/sparql?query={}", encode(ASK)),
        "application/json",
    );
    assert_eq!(ok.json()["boolean"], true, "the server answers on");
}

/// The symbolic backend, slowed down so a job is still running while the test looks at it.
struct Slow(SymbolicBackend);

impl ExecutionBackend for Slow {
    fn name(&self) -> &str {
        "slow"
    }
    fn reset(&mut self, scene: &Scene) -> Result<(), Failure> {
        self.0.reset(scene)
    }
    fn execute(&mut self, c: &Command) -> Result<Observation, Failure> {
        std::thread::sleep(Duration::from_millis(40));
        self.0.execute(c)
    }
}

/// Fails skill `.1`, as a physics backend that cannot reach a pose would.
struct Failing(SymbolicBackend, usize);

impl ExecutionBackend for Failing {
    fn name(&self) -> &str {
        "failing"
    }
    fn reset(&mut self, scene: &Scene) -> Result<(), Failure> {
        self.0.reset(scene)
    }
    fn execute(&mut self, c: &Command) -> Result<Observation, Failure> {
        if c.index == self.1 {
            return Err(Failure::Unreachable(format!(
                "no pose for skill {}",
                c.index
            )));
        }
        self.0.execute(c)
    }
}

/// Starts the job `path` asks for (`202`) and returns its final status.
fn finished(s: &Server, path: &str) -> serde_json::Value {
    let started = s.call("POST", path, &[], None);
    assert_eq!(started.status, 202, "{}", started.text());
    s.wait_job(started.json()["job"].as_u64().unwrap())
}

#[test]
fn jobs_are_bounded_report_progress_and_fail_with_reasons() {
    let mut backends = Backends::default();
    backends.add("slow", Arc::new(|| Box::new(Slow(SymbolicBackend::new()))));
    // Skill 4 is the pin's insertion (failed, the pin is to be put back by a Release under the
    // same number, which fails too: that stops the run); skill 3 its grasp (the pin is left out
    // and the rest goes on).
    backends.add(
        "failing",
        Arc::new(|| Box::new(Failing(SymbolicBackend::new(), 4))),
    );
    backends.add(
        "no-pin",
        Arc::new(|| Box::new(Failing(SymbolicBackend::new(), 3))),
    );
    let s = Server::with_backends(
        Config {
            max_jobs: 1,
            ..Config::default()
        },
        backends,
    );
    s.prepare("thesis/bdu.json");
    s.prepare("thesis/switch.json");
    let first = s.call("POST", "/assemblies/bdu/execute?backend=slow", &[], None);
    assert_eq!(first.status, 202, "{}", first.text());
    let job = first.json()["job"].as_u64().unwrap();
    s.call("POST", "/assemblies/bdu/execute", &[], None)
        .problem(409, "job-running");
    let full = s.call("POST", "/assemblies/switch/execute", &[], None);
    full.problem(429, "too-many-jobs");
    assert_eq!(full.headers["retry-after"], "1");
    // Progress while it runs.
    let mut saw_running = false;
    for _ in 0..200 {
        let j = s.get(&format!("/jobs/{job}")).json();
        if j["state"] == "running" && j["current_skill"]["index"].as_u64().unwrap_or(0) > 1 {
            assert!(j["skills_done"].as_u64().unwrap() < j["skills_total"].as_u64().unwrap());
            assert!(j["current_skill"]["skill"].as_str().unwrap().contains(' '));
            saw_running = true;
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    assert!(saw_running, "the job was seen running with a current skill");
    assert_eq!(s.wait_job(job)["state"], "done");
    // The slot is free again; a failing backend fails the job with the reason.
    let failed = finished(&s, "/assemblies/switch/execute?backend=failing");
    assert_eq!(failed["state"], "failed", "{failed}");
    assert_eq!(failed["skills_done"], 3);
    let error = failed["errors"][0].as_str().unwrap();
    assert!(
        error.contains("skill 4") && error.contains("unreachable"),
        "{error}"
    );
    assert!(!failed["state_at_stop"].as_array().unwrap().is_empty());
    // A part the backend cannot take is left out; the job runs on and fails naming it.
    let partial = finished(&s, "/assemblies/switch/execute?backend=no-pin");
    assert_eq!(partial["state"], "failed", "{partial}");
    let error = partial["errors"][0].as_str().unwrap();
    assert!(
        error.starts_with("skill 3: Pin:1 left out") && error.contains("unreachable"),
        "{error}"
    );
    // The baton's release, after the pin's skills, still ran.
    assert_eq!(partial["skills_done"], 3, "{partial}");
}

#[test]
fn an_interpretation_failing_the_checks_is_not_executed() {
    let s = Server::start(Config::default());
    s.prepare("thesis/switch.json");
    let graph = "https://flexasm.org/kb/switch";
    // The switch's interpretation passes the checks; mark it as failing one, as a broken
    // interpretation would (the checks themselves are tested in tests/dispatch.rs).
    {
        let mut records = s.state.records();
        let record = records.get_mut(graph).unwrap();
        let mut i = (**record.interpretation.as_ref().unwrap()).clone();
        i.violations.push(flexasm::interpret::checks::Violation {
            skill: 2,
            check: flexasm::interpret::checks::NOT_GRASPED,
            message: "Insert of a part no arm holds".into(),
        });
        record.interpretation = Some(Arc::new(i));
    }
    let p = s
        .call("POST", "/assemblies/switch/execute", &[], None)
        .problem(409, "checks-failed");
    assert!(p["detail"].as_str().unwrap().contains("skill 2"), "{p}");
    assert_eq!(s.state.jobs().active(), 0, "no job was started");
    // Interpreting again replaces it, and then it runs.
    s.call("POST", "/assemblies/switch/interpret", &[], None);
    let job = s
        .call("POST", "/assemblies/switch/execute", &[], None)
        .json()["job"]
        .as_u64()
        .unwrap();
    assert_eq!(s.wait_job(job)["state"], "done");
}

#[test]
fn updates_are_refused_when_the_server_has_no_token() {
    let s = Server::start(Config::default());
    for (method, path, ct) in [
        ("POST", "/update".to_string(), "application/sparql-update"),
        (
            "PUT",
            format!("/store?graph={}", encode("http://example.org/g")),
            "text/turtle",
        ),
        ("DELETE", "/store?default".to_string(), "text/turtle"),
    ] {
        let body = (method != "DELETE").then(|| b"<http://a> <http://b> <http://c> .".to_vec());
        s.call(method, &path, &[("Content-Type", ct), AUTH], body)
            .problem(403, "updates-disabled");
    }
}

#[test]
fn documents_sent_as_text_may_not_name_mesh_files_on_the_server() {
    let s = Server::start(Config::default());
    let mut doc: serde_json::Value =
        serde_json::from_slice(&std::fs::read(fixture("thesis/perfume.json")).unwrap()).unwrap();
    doc["parts"][1]["shape"] = serde_json::json!({"mesh": {"path": "/etc/passwd"}});
    let p = s
        .post("/assemblies", "application/json", doc.to_string())
        .problem(422, "invalid-document");
    assert_eq!(p["problems"][0]["path"], "parts[1].shape.mesh", "{p}");
    assert!(p["problems"][0]["fix"].as_str().unwrap().contains("--load"));
    assert_eq!(
        s.get("/assemblies").json()["assemblies"],
        serde_json::json!([])
    );
}
