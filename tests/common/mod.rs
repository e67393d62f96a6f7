//! Helpers shared by the HTTP API tests.
pub mod server;
