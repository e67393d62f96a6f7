//! The HTTP API against a server on a loopback port, with a Rust HTTP client (ureq): the
//! SPARQL 1.1 Protocol, the Graph Store Protocol, the domain API from import to execution, the
//! change feed and the OpenAPI document. Bad input is in tests/http_errors.rs.

mod common;

use std::collections::BTreeSet;
use std::io::{BufRead, BufReader};
use std::time::Duration;

use common::server::{encode, fixture, with_token, Server, AUTH};
use flexasm::api::Config;
use flexasm::import::import_path;
use flexasm::KnowledgeBase;
use oxigraph::io::{RdfFormat, RdfParser};
use serde_json::Value;

fn triples(body: &[u8], format: RdfFormat) -> usize {
    RdfParser::from_format(format)
        .for_slice(body)
        .collect::<Result<Vec<_>, _>>()
        .unwrap_or_else(|e| panic!("{format} does not parse: {e}"))
        .len()
}

fn csv_rows(text: &str) -> Vec<Vec<String>> {
    csv::Reader::from_reader(text.as_bytes())
        .records()
        .map(|r| r.unwrap().iter().map(str::to_string).collect())
        .collect()
}

/// The expected table of a fixture, as rows of cells (header excluded).
fn expected(name: &str) -> Vec<Vec<String>> {
    csv_rows(&std::fs::read_to_string(fixture(&format!("thesis/expected/{name}"))).unwrap())
}

/// Rows of a `{columns, rows}` answer, in column order.
fn table(v: &Value) -> Vec<Vec<String>> {
    let columns: Vec<&str> = v["columns"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c.as_str().unwrap())
        .collect();
    v["rows"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| {
            columns
                .iter()
                .map(|c| r[*c].as_str().unwrap().to_string())
                .collect()
        })
        .collect()
}

const PARTS: &str = "SELECT ?p WHERE { ?p a fa:Part }";

#[test]
fn sparql_protocol_by_get_and_post_in_every_format() {
    let s = Server::start(Config::default());
    s.import("thesis/bdu.json");
    // The same count as the in-process store after the same import.
    let kb = KnowledgeBase::new().unwrap();
    import_path(&kb, &fixture("thesis/bdu.json"), false).unwrap();
    let want = flexasm::store::rows::solutions(
        kb.query("PREFIX fa: <https://flexasm.org/ontology/assembly_base#> SELECT ?p WHERE { GRAPH ?g { ?p a fa:Part } }")
            .unwrap(),
    )
    .unwrap()
    .len();
    assert_eq!(s.select(PARTS).len(), want);

    let q = format!("query={}", encode(PARTS));
    let csv = s.call(
        "POST",
        "/sparql",
        &[
            ("Content-Type", "application/x-www-form-urlencoded"),
            ("Accept", "text/csv"),
        ],
        Some(q.clone().into_bytes()),
    );
    assert_eq!((csv.status, csv.content_type.as_str()), (200, "text/csv"));
    assert_eq!(csv_rows(&csv.text()).len(), want);
    let tsv = s.call(
        "POST",
        "/sparql",
        &[
            ("Content-Type", "application/sparql-query"),
            ("Accept", "text/tab-separated-values"),
        ],
        Some(PARTS.as_bytes().to_vec()),
    );
    assert_eq!(tsv.content_type, "text/tab-separated-values");
    assert_eq!(
        tsv.text().lines().count(),
        want + 1,
        "header + one line per row"
    );
    let xml = s.get_as(&format!("/sparql?{q}"), "application/sparql-results+xml");
    assert_eq!(xml.content_type, "application/sparql-results+xml");
    assert_eq!(xml.text().matches("<result>").count(), want);
    // SPARQLWrapper's JSON Accept list, and q-values.
    let j = s.get_as(
        &format!("/sparql?{q}"),
        "application/sparql-results+json,application/json,text/javascript,application/javascript",
    );
    assert_eq!(j.content_type, "application/sparql-results+json");
    let csv2 = s.get_as(&format!("/sparql?{q}"), "application/json;q=0.5, text/csv");
    assert_eq!(csv2.content_type, "text/csv");
    let ask = s.get_as(
        &format!("/sparql?query={}", encode("ASK { ?p a fa:Part }")),
        "application/sparql-results+json",
    );
    assert_eq!(ask.json()["boolean"], true);

    // CONSTRUCT in the three graph syntaxes: the same triples.
    let construct = format!(
        "/sparql?query={}",
        encode("CONSTRUCT { ?p a fa:Part ; rdfs:label ?l } WHERE { ?p a fa:Part ; rdfs:label ?l }")
    );
    let mut counts = Vec::new();
    for (accept, format) in [
        ("text/turtle", RdfFormat::Turtle),
        ("application/rdf+xml", RdfFormat::RdfXml),
        ("application/n-triples", RdfFormat::NTriples),
    ] {
        let a = s.get_as(&construct, accept);
        assert_eq!((a.status, a.content_type.as_str()), (200, accept));
        counts.push(triples(&a.body, format));
    }
    assert_eq!(counts, vec![2 * want; 3]);
    let describe = s.get_as(
        &format!(
            "/sparql?query={}",
            encode("DESCRIBE <https://flexasm.org/kb/bdu/assembly>")
        ),
        "application/n-triples",
    );
    assert!(triples(&describe.body, RdfFormat::NTriples) > 0);
}

#[test]
fn protocol_dataset_parameters_bind_the_default_graph() {
    let s = Server::start(Config::default());
    s.import("thesis/bdu.json");
    s.import("thesis/switch.json");
    // The planner's query, bound to one graph as src/plan/load.rs binds it in-process.
    let parts = include_str!("../queries/plan/parts.rq");
    let bound = |graph: &str| {
        let a = s.get_as(
            &format!(
                "/sparql?query={}&default-graph-uri={}",
                encode(parts),
                encode(graph)
            ),
            "application/sparql-results+json",
        );
        assert_eq!(a.status, 200, "{}", a.text());
        a.json()["results"]["bindings"].as_array().unwrap().len()
    };
    let (bdu, switch) = (
        bound("https://flexasm.org/kb/bdu"),
        bound("https://flexasm.org/kb/switch"),
    );
    assert!(bdu > 0 && switch > 0 && bdu != switch);
    assert_eq!(
        s.select(PARTS).len(),
        bdu + switch,
        "no parameters: the union"
    );
    // named-graph-uri alone: an empty default graph, only that graph for GRAPH.
    let named = s.get_as(
        &format!(
            "/sparql?query={}&named-graph-uri={}",
            encode("SELECT DISTINCT ?g WHERE { { ?s ?p ?o } UNION { GRAPH ?g { ?s ?p ?o } } }"),
            encode("https://flexasm.org/kb/switch")
        ),
        "application/sparql-results+json",
    );
    let rows = named.json()["results"]["bindings"].clone();
    assert_eq!(rows.as_array().unwrap().len(), 1, "{rows}");
    assert_eq!(rows[0]["g"]["value"], "https://flexasm.org/kb/switch");
}

#[test]
fn updates_need_the_token_and_are_transactional() {
    let open = Server::start(Config::default());
    let update = |s: &Server, headers: &[(&str, &str)], text: &str| {
        let mut h = vec![("Content-Type", "application/sparql-update")];
        h.extend_from_slice(headers);
        s.call("POST", "/update", &h, Some(text.as_bytes().to_vec()))
    };
    let insert = "INSERT DATA { GRAPH <http://example.org/u> { <http://example.org/a> <http://example.org/b> 1 } }";
    update(&open, &[], insert).problem(403, "updates-disabled");
    let s = Server::start(with_token());
    let missing = update(&s, &[], insert);
    missing.problem(403, "missing-token");
    assert_eq!(missing.headers["www-authenticate"], "Bearer");
    update(&s, &[("Authorization", "Bearer nope")], insert).problem(403, "bad-token");
    let ask = |s: &Server| {
        s.get_as(
            &format!(
                "/sparql?query={}",
                encode("ASK { GRAPH ?g { <http://example.org/a> ?p ?o } }")
            ),
            "application/json",
        )
        .json()["boolean"]
            .clone()
    };
    assert_eq!(ask(&s), false, "refused updates wrote nothing");
    let ok = update(&s, &[AUTH], insert);
    assert_eq!(ok.status, 204, "{}", ok.text());
    assert_eq!(ask(&s), true);
    // The form encoding too; a failing second operation undoes the first.
    let before = s.quads();
    let failing = format!(
        "update={}",
        encode("INSERT DATA { <http://example.org/x> <http://example.org/y> 2 } ; LOAD <http://127.0.0.1:9/nothing.ttl>")
    );
    let a = s.call(
        "POST",
        "/update",
        &[("Content-Type", "application/x-www-form-urlencoded"), AUTH],
        Some(failing.into_bytes()),
    );
    a.problem(400, "sparql");
    assert_eq!(s.quads(), before, "the failed update left nothing behind");
}

#[test]
fn graph_store_put_get_post_delete() {
    let s = Server::start(with_token());
    let g = format!("/store?graph={}", encode("http://example.org/graph"));
    let ttl = "@prefix ex: <http://example.org/> . ex:a ex:b ex:c , ex:d .";
    let put = |body: &str, ct: &str| {
        s.call(
            "PUT",
            &g,
            &[("Content-Type", ct), AUTH],
            Some(body.as_bytes().to_vec()),
        )
    };
    assert_eq!(put(ttl, "text/turtle").status, 201, "created");
    assert_eq!(put(ttl, "text/turtle").status, 204, "replaced");
    for (accept, format) in [
        ("text/turtle", RdfFormat::Turtle),
        ("application/rdf+xml", RdfFormat::RdfXml),
        ("application/n-triples", RdfFormat::NTriples),
    ] {
        let a = s.get_as(&g, accept);
        assert_eq!((a.status, a.content_type.as_str()), (200, accept));
        assert_eq!(triples(&a.body, format), 2);
    }
    // RDF/XML in, merged by POST.
    let rdfxml = r#"<?xml version="1.0"?><rdf:RDF xmlns:rdf="http://www.w3.org/1999/02/22-rdf-syntax-ns#" xmlns:ex="http://example.org/"><rdf:Description rdf:about="http://example.org/e"><ex:b rdf:resource="http://example.org/f"/></rdf:Description></rdf:RDF>"#;
    let post = s.call(
        "POST",
        &g,
        &[("Content-Type", "application/rdf+xml"), AUTH],
        Some(rdfxml.as_bytes().to_vec()),
    );
    assert_eq!(post.status, 204, "{}", post.text());
    assert_eq!(
        triples(
            &s.get_as(&g, "application/n-triples").body,
            RdfFormat::NTriples
        ),
        3
    );
    // A malformed body changes nothing.
    put("ex:a ex:b", "text/turtle").problem(400, "rdf-syntax");
    assert_eq!(
        triples(
            &s.get_as(&g, "application/n-triples").body,
            RdfFormat::NTriples
        ),
        3
    );
    // The default graph.
    let d = s.call(
        "PUT",
        "/store?default",
        &[("Content-Type", "application/n-triples"), AUTH],
        Some(b"<http://example.org/s> <http://example.org/p> \"o\" .\n".to_vec()),
    );
    assert_eq!(d.status, 204);
    assert_eq!(
        triples(
            &s.get_as("/store?default", "text/turtle").body,
            RdfFormat::Turtle
        ),
        1
    );
    assert_eq!(s.call("DELETE", &g, &[AUTH], None).status, 204);
    s.get(&g).problem(404, "unknown-graph");
    s.call("DELETE", &g, &[AUTH], None)
        .problem(404, "unknown-graph");
}

#[test]
fn an_exported_assembly_goes_back_in_through_the_store_and_the_api() {
    let s = Server::start(with_token());
    s.prepare("thesis/switch.json");
    let iri = "https://flexasm.org/kb/switch";
    let before = s
        .select(&format!(
            "SELECT * WHERE {{ GRAPH <{iri}> {{ ?s ?p ?o }} }}"
        ))
        .len();
    let owl = s.get("/assemblies/switch.owl");
    assert_eq!(owl.status, 200);
    assert_eq!(owl.content_type, "application/rdf+xml");
    assert!(owl.headers["content-disposition"]
        .to_str()
        .unwrap()
        .contains("switch.owl"));
    assert_eq!(triples(&owl.body, RdfFormat::RdfXml), before);
    // Protégé's way back: PUT the (edited) file to the assembly's graph.
    let g = format!("/store?graph={}", encode(iri));
    let put = s.call(
        "PUT",
        &g,
        &[("Content-Type", "application/rdf+xml"), AUTH],
        Some(owl.body.clone()),
    );
    assert_eq!(put.status, 204, "{}", put.text());
    let after = s
        .select(&format!(
            "SELECT * WHERE {{ GRAPH <{iri}> {{ ?s ?p ?o }} }}"
        ))
        .len();
    assert_eq!(after, before);
    // Into a fresh server through POST /assemblies, as OWL.
    let fresh = Server::start(Config::default());
    let a = fresh.post("/assemblies", "application/rdf+xml", owl.body);
    assert_eq!(a.status, 201, "{}", a.text());
    assert_eq!(a.json()["id"], "switch");
    assert_eq!(a.json()["triples"].as_u64().unwrap() as usize, before);
    // The standalone export carries the schema.
    let standalone = s.get("/assemblies/switch.owl?standalone=true");
    assert!(triples(&standalone.body, RdfFormat::RdfXml) > before);
}

#[test]
fn import_plan_interpret_execute_as_the_thesis_tables() {
    let s = Server::start(Config::default());
    let imported = s.import("thesis/bdu.json");
    assert_eq!(imported["id"], "bdu");
    assert_eq!(imported["iri"], "https://flexasm.org/kb/bdu");
    let list = s.get("/assemblies").json();
    assert_eq!(list["assemblies"][0]["id"], "bdu");
    assert_eq!(list["assemblies"][0]["status"]["planned"], false);
    let d = s.get("/assemblies/bdu").json();
    assert_eq!(
        d["part_list"].as_array().unwrap().len() as u64,
        d["parts"].as_u64().unwrap()
    );
    assert_eq!(d["snapshot_list"].as_array().unwrap().len(), 4);
    assert!(!d["snapshot_list"][0]["grounded"]
        .as_array()
        .unwrap()
        .is_empty());
    assert_eq!(d["lint"]["checked"], true);
    assert_eq!(d["lint"]["errors"], 0);

    let planned = s.call("POST", "/assemblies/bdu/plan", &[], None).json();
    assert_eq!(table(&planned), expected("bdu.plan.csv"));
    let stored = s.get("/assemblies/bdu/plan").json();
    assert_eq!(
        table(&stored),
        expected("bdu.plan.csv"),
        "read back from the store"
    );
    let skills = s
        .call("POST", "/assemblies/bdu/interpret?arms=2", &[], None)
        .json();
    assert_eq!(table(&skills), expected("bdu.skills.csv"));
    assert_eq!(skills["violations"].as_array().unwrap().len(), 0);
    let one_arm = s.call("POST", "/assemblies/bdu/interpret?arms=1", &[], None);
    let p = one_arm.problem(422, "unprocessable");
    assert!(p["detail"].as_str().unwrap().contains("two arms"), "{p}");
    let three = s
        .call("POST", "/assemblies/bdu/interpret?arms=3", &[], None)
        .json();
    assert_eq!(three["arms"], serde_json::json!(["left", "right", "arm3"]));
    s.call("POST", "/assemblies/bdu/interpret", &[], None);

    let job = s.call("POST", "/assemblies/bdu/execute", &[], None);
    assert_eq!(job.status, 202, "{}", job.text());
    let id = job.json()["job"].as_u64().unwrap();
    assert_eq!(job.headers["location"], format!("/jobs/{id}").as_str());
    let done = s.wait_job(id);
    assert_eq!(done["state"], "done", "{done}");
    assert_eq!(done["skills_done"], done["skills_total"]);
    assert_eq!(
        done["skills_total"].as_u64().unwrap() as usize,
        expected("bdu.skills.csv").len()
    );
    let status = &s.get("/assemblies").json()["assemblies"][0]["status"];
    assert_eq!(
        status["executed"], true,
        "the execution log is in the store"
    );
}

#[test]
fn yaml_documents_are_imported_too() {
    let s = Server::start(Config::default());
    let doc: Value =
        serde_json::from_str(&std::fs::read_to_string(fixture("thesis/perfume.json")).unwrap())
            .unwrap();
    let yaml = serde_yaml_ng::to_string(&doc).unwrap();
    let a = s.post("/assemblies", "application/yaml", yaml);
    assert_eq!(a.status, 201, "{}", a.text());
    assert_eq!(a.headers["location"], "/assemblies/perfume");
}

/// Reads server-sent events until one of `kind` arrives.
fn events_until(s: &Server, since: u64, kind: &str) -> Vec<(u64, String)> {
    let agent = ureq::Agent::new_with_config(
        ureq::Agent::config_builder()
            .timeout_global(Some(Duration::from_secs(20)))
            .build(),
    );
    let response = agent
        .get(s.url("/events"))
        .header("Last-Event-ID", since.to_string())
        .call()
        .unwrap();
    assert!(response.headers()["content-type"]
        .to_str()
        .unwrap()
        .starts_with("text/event-stream"));
    let mut reader = BufReader::new(response.into_body().into_reader());
    let (mut out, mut id, mut line) = (Vec::new(), 0, String::new());
    loop {
        line.clear();
        assert!(reader.read_line(&mut line).unwrap() > 0, "stream ended");
        if let Some(v) = line.trim_end().strip_prefix("id: ") {
            id = v.parse().unwrap();
        } else if let Some(k) = line.trim_end().strip_prefix("event: ") {
            out.push((id, k.to_string()));
            if k == kind {
                return out;
            }
        }
    }
}

#[test]
fn the_change_feed_announces_every_step_with_increasing_revisions() {
    let s = Server::start(Config::default());
    s.prepare("thesis/switch.json");
    let id = s
        .call("POST", "/assemblies/switch/execute", &[], None)
        .json()["job"]
        .as_u64()
        .unwrap();
    s.wait_job(id);
    let seen = events_until(&s, 0, "execute");
    let kinds: BTreeSet<&str> = seen.iter().map(|(_, k)| k.as_str()).collect();
    for k in ["import", "plan", "interpret", "skill", "execute"] {
        assert!(kinds.contains(k), "{k} missing from {seen:?}");
    }
    let revisions: Vec<u64> = seen.iter().map(|(r, _)| *r).collect();
    assert!(revisions.windows(2).all(|w| w[0] < w[1]), "{revisions:?}");
    assert_eq!(revisions[0], 1);
    assert_eq!(
        *revisions.last().unwrap(),
        s.get("/health").json()["revision"].as_u64().unwrap()
    );
    // Resuming after the plan event replays only what came after it.
    let plan_rev = seen.iter().find(|(_, k)| k == "plan").unwrap().0;
    let resumed = events_until(&s, plan_rev, "interpret");
    assert_eq!(resumed, vec![(plan_rev + 1, "interpret".to_string())]);
}

#[test]
fn openapi_describes_every_route_and_nothing_else() {
    let s = Server::start(Config::default());
    let doc = s.get("/openapi.json").json();
    assert!(doc["openapi"].as_str().unwrap().starts_with("3."));
    let paths: BTreeSet<String> = doc["paths"].as_object().unwrap().keys().cloned().collect();
    let routes: BTreeSet<String> = [
        "/sparql",
        "/update",
        "/store",
        "/assemblies",
        "/assemblies/{id}",
        "/assemblies/{id}/plan",
        "/assemblies/{id}/interpret",
        "/assemblies/{id}/execute",
        "/jobs/{id}",
        "/events",
        "/health",
        "/openapi.json",
    ]
    .iter()
    .map(|p| p.to_string())
    .collect();
    assert_eq!(paths, routes);
    // Every documented method is routed: none of them is an unknown route or a 405.
    for (path, item) in doc["paths"].as_object().unwrap() {
        for method in item.as_object().unwrap().keys() {
            if path == "/events" {
                continue; // a stream; tested above
            }
            let a = s.call(
                &method.to_uppercase(),
                &path.replace("{id}", "1"),
                &[],
                None,
            );
            assert_ne!(a.status, 405, "{method} {path}: {}", a.text());
            if a.status == 404 {
                assert_ne!(
                    a.json()["type"],
                    "https://flexasm.org/problems/unknown-route",
                    "{method} {path}"
                );
            }
        }
    }
}
