//! Load on the SPARQL endpoint: 64 concurrent clients, 1 000 planner queries each, against a
//! server in this process holding the BDU, and the same queries run in-process for the ratio.
//!
//! `cargo bench --bench http_load` prints throughput, p50/p99 latency and errors (which must be
//! zero). The queries are the five `queries/plan/*.rq` SELECTs that `src/plan/load.rs` runs,
//! bound to the assembly's graph as the planner binds them (`default-graph-uri` over HTTP,
//! `KnowledgeBase::query_graph` in-process), cycled by every client. Each client is a thread with
//! its own keep-alive connection (ureq). Results are requested as SPARQL JSON; the first round
//! of every client is parsed and its row counts compared with the in-process ones.
//!
//! In-process figures: the same 64 000 queries, executed and their solutions collected (what the
//! planner does), on 2 threads (the machine's cores) and on 64 threads, and once more with the
//! results also serialised to SPARQL JSON (the server's share of the work that is not HTTP).
//!
//! `FLEXASM_BENCH_CLIENTS` and `FLEXASM_BENCH_QUERIES` change 64 and 1 000.

use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use flexasm::api::{self, AppState, Config};
use flexasm::store::rows::solutions;
use flexasm::KnowledgeBase;
use oxigraph::sparql::results::{QueryResultsFormat, QueryResultsSerializer};
use oxigraph::sparql::QueryResults;

/// The queries `src/plan/load.rs` runs, in its order.
const QUERIES: [(&str, &str); 5] = [
    ("snapshots", include_str!("../queries/plan/snapshots.rq")),
    ("parts", include_str!("../queries/plan/parts.rq")),
    (
        "connections",
        include_str!("../queries/plan/connections.rq"),
    ),
    ("grounded", include_str!("../queries/plan/grounded.rq")),
    ("contacts", include_str!("../queries/plan/contacts.rq")),
];

fn env(name: &str, default: usize) -> usize {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn percentile(sorted: &[Duration], p: f64) -> Duration {
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

/// Runs `total` queries on `threads` threads in-process; returns queries per second.
fn in_process(
    kb: &Arc<KnowledgeBase>,
    graph: &oxigraph::model::NamedNode,
    threads: usize,
    total: usize,
    serialise: bool,
) -> f64 {
    let next = AtomicUsize::new(0);
    let start = Instant::now();
    std::thread::scope(|scope| {
        for _ in 0..threads {
            scope.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                if i >= total {
                    break;
                }
                let q = QUERIES[i % QUERIES.len()].1;
                let results = kb.query_graph(q, graph).unwrap();
                if serialise {
                    let QueryResults::Solutions(s) = results else {
                        panic!("a SELECT")
                    };
                    let mut out = Vec::new();
                    let mut ser = QueryResultsSerializer::from_format(QueryResultsFormat::Json)
                        .serialize_solutions_to_writer(&mut out, s.variables().to_vec())
                        .unwrap();
                    for row in s {
                        ser.serialize(&row.unwrap()).unwrap();
                    }
                    ser.finish().unwrap();
                    std::hint::black_box(out);
                } else {
                    std::hint::black_box(solutions(results).unwrap());
                }
            });
        }
    });
    total as f64 / start.elapsed().as_secs_f64()
}

fn main() {
    let clients = env("FLEXASM_BENCH_CLIENTS", 64);
    let per_client = env("FLEXASM_BENCH_QUERIES", 1_000);
    let total = clients * per_client;
    let bdu = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/thesis/bdu.json");

    // In-process reference on its own store (same import, same queries).
    let kb = Arc::new(KnowledgeBase::new().unwrap());
    let summary = flexasm::import::import_path(&kb, &bdu, false).unwrap();
    let graph = kb.resolve_assembly(&summary.graph).unwrap();
    let rows: Vec<usize> = QUERIES
        .iter()
        .map(|(_, q)| solutions(kb.query_graph(q, &graph).unwrap()).unwrap().len())
        .collect();
    in_process(&kb, &graph, 2, 2_000, false); // warm-up
    let local_2 = in_process(&kb, &graph, 2, total, false);
    let local_64 = in_process(&kb, &graph, 64, total, false);
    let local_json = in_process(&kb, &graph, 2, total, true);

    // The server, on tokio's default multi-thread runtime (one worker per core).
    let state = AppState::new(KnowledgeBase::new().unwrap(), Config::default());
    api::assemblies::load_file(&state, &bdu).unwrap();
    let (addr_tx, addr_rx) = std::sync::mpsc::channel();
    let (stop_tx, stop_rx) = tokio::sync::oneshot::channel::<()>();
    let server = std::thread::spawn(move || {
        let rt = tokio::runtime::Builder::new_multi_thread()
            .enable_all()
            .build()
            .unwrap();
        rt.block_on(async move {
            let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
            addr_tx.send(listener.local_addr().unwrap()).unwrap();
            api::serve(listener, state, async {
                let _ = stop_rx.await;
            })
            .await
            .unwrap();
        });
    });
    let addr: std::net::SocketAddr = addr_rx.recv().unwrap();
    let enc = |s: &str| form_urlencoded::byte_serialize(s.as_bytes()).collect::<String>();
    let urls: Vec<String> = QUERIES
        .iter()
        .map(|(_, q)| {
            format!(
                "http://{addr}/sparql?query={}&default-graph-uri={}",
                enc(q),
                enc(graph.as_str())
            )
        })
        .collect();

    let errors = AtomicUsize::new(0);
    let start = Instant::now();
    let mut latencies: Vec<Duration> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..clients)
            .map(|c| {
                let (urls, rows, errors) = (&urls, &rows, &errors);
                scope.spawn(move || {
                    let agent = ureq::Agent::new_with_config(
                        ureq::Agent::config_builder()
                            .http_status_as_error(false)
                            .timeout_global(Some(Duration::from_secs(60)))
                            .build(),
                    );
                    let mut lat = Vec::with_capacity(per_client);
                    for i in 0..per_client {
                        // Clients start at different queries, so all five are always in flight.
                        let k = (c + i) % urls.len();
                        let t = Instant::now();
                        let ok = match agent
                            .get(&urls[k])
                            .header("Accept", "application/sparql-results+json")
                            .call()
                        {
                            Ok(mut r) if r.status() == 200 => match r.body_mut().read_to_vec() {
                                Ok(body) if i < urls.len() => {
                                    serde_json::from_slice::<serde_json::Value>(&body)
                                        .ok()
                                        .and_then(|v| {
                                            v["results"]["bindings"].as_array().map(Vec::len)
                                        })
                                        == Some(rows[k])
                                }
                                Ok(_) => true,
                                Err(_) => false,
                            },
                            _ => false,
                        };
                        lat.push(t.elapsed());
                        if !ok {
                            errors.fetch_add(1, Ordering::Relaxed);
                        }
                    }
                    lat
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().unwrap())
            .collect()
    });
    let elapsed = start.elapsed().as_secs_f64();
    let _ = stop_tx.send(());
    server.join().unwrap();
    latencies.sort();
    let http = total as f64 / elapsed;
    let errors = errors.into_inner();
    let best_local = local_2.max(local_64);
    println!(
        "BDU ({} triples), {} planner queries ({}), rows per query {:?}",
        summary.triples,
        QUERIES.len(),
        QUERIES.map(|(n, _)| n).join(", "),
        rows
    );
    println!();
    println!("| run | queries | seconds | queries/s | p50 ms | p99 ms | errors |");
    println!("|---|---:|---:|---:|---:|---:|---:|");
    println!(
        "| HTTP, {clients} clients × {per_client} | {total} | {elapsed:.2} | {http:.0} | {:.2} | {:.2} | {errors} |",
        percentile(&latencies, 0.5).as_secs_f64() * 1e3,
        percentile(&latencies, 0.99).as_secs_f64() * 1e3,
    );
    println!(
        "| in-process, 2 threads | {total} | {:.2} | {local_2:.0} | | | 0 |",
        total as f64 / local_2
    );
    println!(
        "| in-process, 64 threads | {total} | {:.2} | {local_64:.0} | | | 0 |",
        total as f64 / local_64
    );
    println!("| in-process + JSON serialisation, 2 threads | {total} | {:.2} | {local_json:.0} | | | 0 |", total as f64 / local_json);
    println!();
    println!(
        "ratio HTTP / best in-process: {:.2} (goal ≥ 0.9: {}); HTTP / in-process with serialisation: {:.2}",
        http / best_local,
        if http / best_local >= 0.9 { "met" } else { "MISSED" },
        http / local_json
    );
    assert_eq!(errors, 0, "the load run had errors");
}
