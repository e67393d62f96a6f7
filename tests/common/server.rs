//! A flexasm server on a loopback port inside the test process, and a small blocking client
//! (ureq) that never turns statuses into errors, so tests see every answer as it is.

#![allow(dead_code)] // each test file uses part of it

use std::path::{Path, PathBuf};
use std::time::Duration;

use flexasm::api::{AppState, Backends, Background, Config};
use flexasm::KnowledgeBase;
use serde_json::Value;
use ureq::http;

/// A running server; stopped (gracefully) when dropped.
pub struct Server {
    /// `http://127.0.0.1:<port>`
    pub base: String,
    /// The server's state, shared with it (for tests that arrange what HTTP cannot reach).
    pub state: AppState,
    agent: ureq::Agent,
    _server: Background,
}

/// One answer.
#[derive(Debug)]
pub struct Answer {
    pub status: u16,
    pub content_type: String,
    pub headers: http::HeaderMap,
    pub body: Vec<u8>,
}

impl Answer {
    pub fn text(&self) -> String {
        String::from_utf8_lossy(&self.body).into_owned()
    }

    pub fn json(&self) -> Value {
        serde_json::from_slice(&self.body)
            .unwrap_or_else(|e| panic!("not JSON ({e}): {}", self.text()))
    }

    /// Asserts a problem+json answer of `status` and type slug `slug`; returns the body.
    pub fn problem(&self, status: u16, slug: &str) -> Value {
        assert_eq!(self.status, status, "status of {}", self.text());
        assert_eq!(
            self.content_type,
            "application/problem+json",
            "{}",
            self.text()
        );
        let p = self.json();
        assert_eq!(
            p["type"],
            format!("https://flexasm.org/problems/{slug}"),
            "{p}"
        );
        assert_eq!(p["status"], status);
        assert!(p["title"].as_str().is_some_and(|t| !t.is_empty()), "{p}");
        assert!(
            p["detail"].as_str().is_some_and(|d| d.len() > 20),
            "a detail that says something: {p}"
        );
        p
    }
}

pub fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures")
        .join(name)
}

impl Server {
    pub fn start(config: Config) -> Server {
        Self::with_backends(config, Backends::default())
    }

    pub fn with_backends(config: Config, backends: Backends) -> Server {
        let state = AppState::with_backends(KnowledgeBase::new().unwrap(), config, backends);
        let server = Background::start(state.clone(), "127.0.0.1:0".parse().unwrap()).unwrap();
        let agent = ureq::Agent::new_with_config(
            ureq::Agent::config_builder()
                .http_status_as_error(false)
                .allow_non_standard_methods(true)
                .timeout_global(Some(Duration::from_secs(60)))
                .build(),
        );
        Server {
            base: format!("http://{}", server.addr()),
            state,
            agent,
            _server: server,
        }
    }

    pub fn url(&self, path: &str) -> String {
        format!("{}{path}", self.base)
    }

    /// Any request; `headers` as (name, value).
    pub fn call(
        &self,
        method: &str,
        path: &str,
        headers: &[(&str, &str)],
        body: Option<Vec<u8>>,
    ) -> Answer {
        let mut req = http::Request::builder().method(method).uri(self.url(path));
        for (k, v) in headers {
            req = req.header(*k, *v);
        }
        let response = match body {
            None => self.agent.run(req.body(()).unwrap()),
            Some(b) => self.agent.run(req.body(b).unwrap()),
        }
        .unwrap_or_else(|e| panic!("{method} {path}: {e}"));
        let status = response.status().as_u16();
        let headers = response.headers().clone();
        let content_type = headers
            .get("content-type")
            .and_then(|v| v.to_str().ok())
            .unwrap_or_default()
            .split(';')
            .next()
            .unwrap_or_default()
            .to_string();
        let body = response
            .into_body()
            .with_config()
            .limit(256 * 1024 * 1024)
            .read_to_vec()
            .unwrap();
        Answer {
            status,
            content_type,
            headers,
            body,
        }
    }

    pub fn get(&self, path: &str) -> Answer {
        self.call("GET", path, &[], None)
    }

    pub fn get_as(&self, path: &str, accept: &str) -> Answer {
        self.call("GET", path, &[("Accept", accept)], None)
    }

    pub fn post(&self, path: &str, content_type: &str, body: impl Into<Vec<u8>>) -> Answer {
        self.call(
            "POST",
            path,
            &[("Content-Type", content_type)],
            Some(body.into()),
        )
    }

    /// Imports a fixture document (JSON) through POST /assemblies; returns the answer's JSON.
    pub fn import(&self, fixture_name: &str) -> Value {
        let a = self.post(
            "/assemblies",
            "application/json",
            std::fs::read(fixture(fixture_name)).unwrap(),
        );
        assert_eq!(a.status, 201, "{}", a.text());
        a.json()
    }

    /// Imports, plans and interprets for two arms.
    pub fn prepare(&self, fixture_name: &str) -> String {
        let id = self.import(fixture_name)["id"]
            .as_str()
            .unwrap()
            .to_string();
        let p = self.call("POST", &format!("/assemblies/{id}/plan"), &[], None);
        assert_eq!(p.status, 200, "{}", p.text());
        let i = self.call(
            "POST",
            &format!("/assemblies/{id}/interpret?arms=2"),
            &[],
            None,
        );
        assert_eq!(i.status, 200, "{}", i.text());
        id
    }

    /// Polls a job until it is done or failed.
    pub fn wait_job(&self, job: u64) -> Value {
        for _ in 0..600 {
            let j = self.get(&format!("/jobs/{job}")).json();
            if j["state"] == "done" || j["state"] == "failed" {
                return j;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        panic!("job {job} did not finish");
    }

    /// `SELECT` over /sparql (JSON results); the bindings.
    pub fn select(&self, query: &str) -> Vec<Value> {
        let a = self.get_as(
            &format!("/sparql?query={}", encode(query)),
            "application/sparql-results+json",
        );
        assert_eq!(a.status, 200, "{}", a.text());
        a.json()["results"]["bindings"].as_array().unwrap().to_vec()
    }

    /// Quads in the store, from /health.
    pub fn quads(&self) -> u64 {
        self.get("/health?store=true").json()["quads"]
            .as_u64()
            .unwrap()
    }
}

/// Percent-encodes a query-string value.
pub fn encode(s: &str) -> String {
    form_urlencoded::byte_serialize(s.as_bytes()).collect()
}

/// The token-unlocked configuration most tests use.
pub fn with_token() -> Config {
    Config {
        update_token: Some("t0ken".into()),
        ..Config::default()
    }
}

pub const AUTH: (&str, &str) = ("Authorization", "Bearer t0ken");
