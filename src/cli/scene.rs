//! `flexasm export --scene sdf|urdf`: the kitting scene of an assembly document for a simulator.

use std::io::Write;
use std::path::Path;

use clap::ValueEnum;

use flexasm::error::{Error, Result};
use flexasm::import::{self, InputKind};

/// `--scene` of `export`.
#[derive(Clone, Copy, Debug, ValueEnum)]
#[allow(missing_docs)]
pub enum SceneArg {
    Sdf,
    Urdf,
}

/// `flexasm export --scene`: the kitting scene of a document in the default cell, each part in
/// the tray of the arm that picks it first (the plan is derived and interpreted for two arms),
/// as the rapier backend builds it.
pub fn export_scene(
    kb: &flexasm::KnowledgeBase,
    input: Option<&Path>,
    scene: SceneArg,
    output: Option<&Path>,
) -> Result<i32> {
    use flexasm::backend::scene::{write_scene, SceneFormat};
    let Some(input) = input.filter(|i| import::input_kind(i).ok() == Some(InputKind::Document))
    else {
        return Err(Error::Usage(
            "--scene needs the meshes: give the assembly document, sidecar or o2ac folder".into(),
        ));
    };
    let loaded = import::load_document(input)?;
    let format = match scene {
        SceneArg::Sdf => SceneFormat::Sdf,
        SceneArg::Urdf => SceneFormat::Urdf,
    };
    let summary = kb.insert_assembly(&loaded.assembly, &loaded.analysis, true)?;
    let graph = kb.resolve_assembly(&summary.graph)?;
    flexasm::plan::plan_assembly(kb, &graph)?;
    let (seq, _) = super::interpret_checked(kb, &graph, 2)?;
    let mut backend = flexasm::backend::rapier::RapierBackend::for_sequence(
        &loaded.assembly,
        &loaded.analysis,
        &seq,
        Default::default(),
    );
    let poses = backend
        .kitting_scene(&seq.cell.arms)
        .map_err(|f| Error::Usage(format!("{}: no kitting scene: {f}", input.display())))?;
    let cell = backend.workcell().clone();
    let text = write_scene(&loaded.assembly, &loaded.analysis, &cell, &poses, format)?;
    match output {
        Some(p) => std::fs::write(p, text).map_err(|e| Error::io(p, e))?,
        None => std::io::stdout()
            .write_all(text.as_bytes())
            .map_err(|e| Error::io("<stdout>", e))?,
    }
    Ok(0)
}
