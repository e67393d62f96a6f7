//! # flexasm
//!
//! A knowledge-base service for flexible robotic assembly: a CAD assembly goes in, an OWL
//! knowledge base of its parts, relations and snapshots comes out, and (in later stages) an
//! assembly plan, a dual-arm skill sequence and its execution in simulation.
//!
//! The modules read as the pipeline, each stage feeding the next:
//!
//! | stage | module | what it does |
//! |---|---|---|
//! | ontology | [`ontology`], [`vocab`] | the `assembly_base.owl` schema and its terms |
//! | import | [`import`] | documents (JSON/YAML), o2ac folders and sidecars, graphs (OWL/Turtle) in, every rule checked |
//! | model | [`model`] | the resolved assembly, SI units, names resolved |
//! | analyze | [`analyze`], [`lint`] | geometry: meshes, transforms, offsets, bounding boxes, exact contacts, mass; the modelling rules |
//! | infer | [`infer`] | connections (parent → child, axis, offset) from parts in their final poses, when relations are missing |
//! | plan | [`plan`] | the thesis's plan algorithms over SPARQL; plans written back |
//! | check | [`check`] | insertion feasibility: each action swept along its axis (mesh shape casting) |
//! | store | [`store`] | the embedded oxigraph store, one named graph per assembly |
//! | export | [`export`] | RDF/XML or Turtle of one assembly, deterministic |
//! | interpret | [`interpret`] | the plan as dual-arm skills (Alg. 5.13–5.21), with the experts' checks |
//! | dispatch | [`dispatch`], [`backend`] | skills run on a backend, pre/post-conditions checked in the store |
//! | motion | [`kinematics`] | UR5 forward and analytic inverse kinematics, branch choice, the Sec. 7.3 transformation chain and pre-contact poses |
//! | query | [`query`], [`graph`] | SPARQL with table/JSON/CSV/TSV output; connection graphs as DOT/SVG |
//! | api | [`api`] | `flexasm serve`: SPARQL 1.1 Protocol, Graph Store Protocol, the JSON pipeline API, jobs and change events over HTTP |

pub mod analyze;
pub mod api;
pub mod backend;
pub mod check;
pub mod dispatch;
pub mod error;
pub mod export;
pub mod graph;
pub mod import;
pub mod infer;
pub mod interpret;
pub mod kinematics;
pub mod lint;
pub mod model;
pub mod ontology;
pub mod plan;
pub mod query;
pub mod store;
pub mod vocab;

pub use error::{Error, Problem, Result};
pub use store::KnowledgeBase;
