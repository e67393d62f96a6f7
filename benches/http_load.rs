//! Load on the SPARQL endpoint: 64 concurrent clients, 1 000 planner queries each, against a
//! server in this process holding the BDU, and the same queries run in-process for the ratio.
//!
//! `cargo bench --bench http_load` prints, per run, wall-clock throughput, CPU time per query
//! (user + system of the whole process, from /proc/self/stat: steadier than wall time when other
//! work shares the machine), p50/p99 latency and errors (which must be zero; the bench fails
//! otherwise). The queries are the five `queries/plan/*.rq` SELECTs that `src/plan/load.rs` runs,
//! bound to the assembly's graph as the planner binds them (`default-graph-uri` over HTTP,
//! `KnowledgeBase::query_graph` in-process), cycled by every client. Each client is a thread with
//! its own keep-alive connection (ureq), asking for SPARQL JSON; the first round of every client
//! is parsed and its row counts compared with the in-process ones.
//!
//! Runs, interleaved so that a change of load shows as a difference between the in-process runs:
//! in-process on 2 threads (the machine's cores), HTTP, in-process on 64 threads, in-process with
//! the results also serialised to SPARQL JSON as the server does (its non-HTTP share of the
//! work), and HTTP with `ASK {}` (the cost of a request itself). The client threads run in this
//! process; each reads its own CPU time (/proc/thread-self/stat), so the HTTP rows split the
//! process's CPU into the server's and the clients'.
//!
//! `FLEXASM_BENCH_CLIENTS` and `FLEXASM_BENCH_QUERIES` change 64 and 1 000.

use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use flexasm::api::{self, results_json, AppState, Background, Config};
use flexasm::plan;
use flexasm::store::rows::solutions;
use flexasm::KnowledgeBase;
use oxigraph::sparql::QueryResults;

/// The queries `src/plan/load.rs` runs, in its order.
const QUERIES: [(&str, &str); 5] = plan::QUERIES;

fn env(name: &str, default: usize) -> usize {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// CPU seconds (user + system) this process has used so far, all threads included.
fn cpu_seconds() -> f64 {
    proc_cpu("/proc/self/stat")
}

/// CPU seconds the calling thread has used so far.
fn thread_cpu_seconds() -> f64 {
    proc_cpu("/proc/thread-self/stat")
}

fn proc_cpu(file: &str) -> f64 {
    let stat = std::fs::read_to_string(file).unwrap_or_default();
    // Fields after the command name (which is in parentheses and may hold spaces).
    let rest = stat.rsplit_once(')').map(|(_, r)| r).unwrap_or("");
    let f: Vec<f64> = rest
        .split_whitespace()
        .map(|x| x.parse().unwrap_or(0.0))
        .collect();
    // utime and stime are fields 14 and 15 of the line, 12 and 13 after the name; clock ticks
    // are 100 per second on Linux.
    (f.get(11).copied().unwrap_or(0.0) + f.get(12).copied().unwrap_or(0.0)) / 100.0
}

/// Wall-clock queries per second and CPU microseconds per query of `f`, which runs `n` queries.
fn measure(n: usize, f: impl FnOnce()) -> (f64, f64, f64) {
    let (t, c) = (Instant::now(), cpu_seconds());
    f();
    let (wall, cpu) = (t.elapsed().as_secs_f64(), cpu_seconds() - c);
    (wall, n as f64 / wall, cpu / n as f64 * 1e6)
}

fn percentile(sorted: &[Duration], p: f64) -> Duration {
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

/// Runs `total` queries on `threads` threads in-process.
fn in_process(
    kb: &KnowledgeBase,
    graph: &oxigraph::model::NamedNode,
    threads: usize,
    total: usize,
    serialise: bool,
) {
    let next = AtomicUsize::new(0);
    std::thread::scope(|scope| {
        for _ in 0..threads {
            scope.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                if i >= total {
                    break;
                }
                let results = kb.query_graph(QUERIES[i % QUERIES.len()].1, graph).unwrap();
                if serialise {
                    // What the server does with SELECT results for a JSON client.
                    let QueryResults::Solutions(s) = results else {
                        panic!("a SELECT")
                    };
                    let mut out = Vec::new();
                    results_json::start(&mut out, s.variables());
                    for (k, row) in s.enumerate() {
                        results_json::solution(&mut out, &row.unwrap(), k == 0);
                    }
                    results_json::finish(&mut out);
                    std::hint::black_box(out);
                } else {
                    std::hint::black_box(solutions(results).unwrap());
                }
            });
        }
    });
}

/// `clients` threads, each with its own keep-alive connection, `per_client` requests each,
/// cycling through `urls`; the first round of each client is checked against `rows` (if
/// given). Returns the sorted latencies, the number of errors and the client threads' CPU
/// seconds (so the server's share of the process's CPU can be told apart).
fn http_load(
    urls: &[String],
    rows: Option<&[usize]>,
    clients: usize,
    per_client: usize,
) -> (Vec<Duration>, usize, f64) {
    let errors = AtomicUsize::new(0);
    let client_cpu = std::sync::Mutex::new(0.0);
    let mut latencies: Vec<Duration> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..clients)
            .map(|c| {
                let (errors, client_cpu) = (&errors, &client_cpu);
                scope.spawn(move || {
                    let cpu_start = thread_cpu_seconds();
                    let agent = ureq::Agent::new_with_config(
                        ureq::Agent::config_builder()
                            .http_status_as_error(false)
                            .timeout_global(Some(Duration::from_secs(60)))
                            .build(),
                    );
                    let mut lat = Vec::with_capacity(per_client);
                    for i in 0..per_client {
                        // Clients start at different queries, so all of them are in flight.
                        let k = (c + i) % urls.len();
                        let t = Instant::now();
                        let response = agent
                            .get(&urls[k])
                            .header("Accept", "application/sparql-results+json")
                            .call();
                        let ok = match response {
                            Ok(mut r) if r.status() == 200 => match r.body_mut().read_to_vec() {
                                Ok(body) => match rows {
                                    Some(rows) if i < urls.len() => {
                                        serde_json::from_slice::<serde_json::Value>(&body)
                                            .ok()
                                            .and_then(|v| {
                                                v["results"]["bindings"].as_array().map(Vec::len)
                                            })
                                            == Some(rows[k])
                                    }
                                    _ => !body.is_empty(),
                                },
                                Err(_) => false,
                            },
                            _ => false,
                        };
                        lat.push(t.elapsed());
                        if !ok {
                            errors.fetch_add(1, Ordering::Relaxed);
                        }
                    }
                    *client_cpu.lock().unwrap() += thread_cpu_seconds() - cpu_start;
                    lat
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().unwrap())
            .collect()
    });
    latencies.sort();
    (
        latencies,
        errors.into_inner(),
        client_cpu.into_inner().unwrap(),
    )
}

fn main() {
    let clients = env("FLEXASM_BENCH_CLIENTS", 64);
    let per_client = env("FLEXASM_BENCH_QUERIES", 1_000);
    let total = clients * per_client;
    let bdu = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/thesis/bdu.json");

    // In-process reference on its own store (same import, same queries).
    let kb = KnowledgeBase::new().unwrap();
    let summary = flexasm::import::import_path(&kb, &bdu, false).unwrap();
    let graph = kb.resolve_assembly(&summary.graph).unwrap();
    let rows: Vec<usize> = QUERIES
        .iter()
        .map(|(_, q)| solutions(kb.query_graph(q, &graph).unwrap()).unwrap().len())
        .collect();
    in_process(&kb, &graph, 2, 2_000, false); // warm-up

    // The server, on tokio's default multi-thread runtime (one worker per core).
    let state = AppState::new(KnowledgeBase::new().unwrap(), Config::default());
    api::assemblies::load_file(&state, &bdu).unwrap();
    let server = Background::start(state, "127.0.0.1:0".parse().unwrap()).unwrap();
    let addr = server.addr();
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
    let ask = vec![format!("http://{addr}/sparql?query={}", enc("ASK {}"))];

    // Interleaved, so a change of load on the machine shows up as a difference between the
    // two in-process runs.
    let mut table = Vec::new();
    let mut row = |name: String,
                   (wall, qps, cpu): (f64, f64, f64),
                   http: Option<&(Vec<Duration>, usize, f64)>| {
        let ms = |p| {
            http.map_or(String::new(), |h| {
                format!("{:.2}", percentile(&h.0, p).as_secs_f64() * 1e3)
            })
        };
        let clients_us = http.map(|h| h.2 / total as f64 * 1e6);
        let server_us = cpu - clients_us.unwrap_or(0.0);
        println!(
            "| {name} | {total} | {wall:.2} | {qps:.0} | {cpu:.0} | {server_us:.0} | {} | {} | {} | {} |",
            clients_us.map_or(String::new(), |c| format!("{c:.0}")),
            ms(0.5),
            ms(0.99),
            http.map_or(0, |h| h.1)
        );
        table.push((name, qps, cpu, server_us));
    };
    println!(
        "BDU ({} triples); {} planner queries ({}), rows {:?}; {clients} clients × {per_client}",
        summary.triples,
        QUERIES.len(),
        QUERIES.map(|(n, _)| n).join(", "),
        rows
    );
    println!();
    println!("| run | queries | seconds | queries/s | CPU µs/query | of which server/in-process | of which clients | p50 ms | p99 ms | errors |");
    println!("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    let m = measure(total, || in_process(&kb, &graph, 2, total, false));
    row("in-process, 2 threads".into(), m, None);
    let mut planner = (Vec::new(), 0, 0.0);
    let m = measure(total, || {
        planner = http_load(&urls, Some(&rows), clients, per_client)
    });
    row(
        format!("HTTP /sparql, {clients} clients"),
        m,
        Some(&planner),
    );
    let m = measure(total, || in_process(&kb, &graph, 64, total, false));
    row("in-process, 64 threads".into(), m, None);
    let m = measure(total, || in_process(&kb, &graph, 2, total, true));
    row("in-process + JSON results, 2 threads".into(), m, None);
    let mut floor = (Vec::new(), 0, 0.0);
    let m = measure(total, || floor = http_load(&ask, None, clients, per_client));
    row(
        format!("HTTP `ASK {{}}` (cost of a request), {clients} clients"),
        m,
        Some(&floor),
    );
    server.stop().unwrap();

    // Both sides saturate the two cores, so on an otherwise idle machine throughput is
    // cores / CPU per query: the CPU ratio is what the goal is judged by. The wall-clock ratio
    // is printed too, but when other processes share the cores the two in-process rows differ
    // and it means little.
    let qps = |i: usize| table[i].1;
    let cpu_ratio = table[0].2 / table[1].2;
    println!();
    println!(
        "throughput ratio HTTP / in-process by CPU per query: {cpu_ratio:.2} (goal ≥ 0.9: {}); server's own CPU per query / in-process: {:.2}; wall-clock ratio this run: {:.2} (in-process runs {:.0} and {:.0} queries/s)",
        if cpu_ratio >= 0.9 { "met" } else { "MISSED" },
        table[1].3 / table[0].2,
        qps(1) / qps(0).max(qps(2)),
        qps(0),
        qps(2),
    );
    let errors = planner.1;
    assert_eq!(errors + floor.1, 0, "the load run had errors");
}
