//! The elementary skills (Sec. 5.1.6.1) and the robot cell they run on.

use oxigraph::model::NamedNodeRef;
use serde::Serialize;

use crate::vocab;

/// The elementary skills of the thesis, plus the multi-contact placeholder.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
pub enum SkillKind {
    /// Open, approach the grasp pose, close.
    Grasp,
    /// Move the held part along the insertion axis into place.
    Insert,
    /// Insert while turning (a screw relation).
    Screw,
    /// Turn a screw back one turn.
    Unscrew,
    /// Move a loosened part within its slot.
    Shift,
    /// Open and go home.
    Release,
    /// A multi-contact action no skill performs yet (the belt).
    MultiContact,
}

impl SkillKind {
    /// Every kind.
    pub const ALL: [SkillKind; 7] = [
        SkillKind::Grasp,
        SkillKind::Insert,
        SkillKind::Screw,
        SkillKind::Unscrew,
        SkillKind::Shift,
        SkillKind::Release,
        SkillKind::MultiContact,
    ];

    /// The name the thesis's tables use.
    pub fn name(self) -> &'static str {
        match self {
            SkillKind::Grasp => "Grasp",
            SkillKind::Insert => "Insert",
            SkillKind::Screw => "Screw",
            SkillKind::Unscrew => "Unscrew",
            SkillKind::Shift => "Shift",
            SkillKind::Release => "Release",
            SkillKind::MultiContact => "Multi",
        }
    }

    /// Parses a table name.
    pub fn parse(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }

    /// The ontology class of skills of this kind.
    pub fn class(self) -> NamedNodeRef<'static> {
        match self {
            SkillKind::Grasp => vocab::GRASP_SKILL,
            SkillKind::Insert => vocab::INSERT_SKILL,
            SkillKind::Screw => vocab::SCREW_SKILL,
            SkillKind::Unscrew => vocab::UNSCREW_SKILL,
            SkillKind::Shift => vocab::SHIFT_SKILL,
            SkillKind::Release => vocab::RELEASE_SKILL,
            SkillKind::MultiContact => vocab::MULTI_CONTACT_SKILL,
        }
    }
}

/// One skill of an interpreted plan, as the thesis's tables show it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Skill {
    /// 1-based position.
    pub index: usize,
    /// What to do.
    pub kind: SkillKind,
    /// Which arm (index into [`Cell::arms`]); none for the multi-contact placeholder.
    #[serde(skip)]
    pub arm: Option<usize>,
    /// The arm's name.
    #[serde(rename = "arm")]
    pub arm_name: Option<String>,
    /// The Target column: the part grasped or released, or for Insert, Screw, Shift and
    /// Unscrew the part approached (held or placed), as the thesis's tables write it.
    pub target: Option<String>,
    /// The Other target column: for Insert, Screw, Shift and Unscrew the part the arm moves.
    pub other: Option<String>,
    /// The plan action executed (1-based), if any.
    #[serde(skip)]
    pub action: Option<usize>,
    /// The Action column: the action's number, or `u+r` for the redo of an undo→redo pair.
    #[serde(rename = "action")]
    pub label: Option<String>,
    /// The action's snapshot name.
    pub snapshot: Option<String>,
    /// A Release that takes its part off the assembly and puts it back on the table (an undo
    /// in the block-world pattern, Sec. 7.2.4): afterwards the part is neither in place nor
    /// attached to anything.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub removal: bool,
}

impl Skill {
    /// The part the arm moves: the grasped or released part, or the part inserted, screwed,
    /// shifted or unscrewed.
    pub fn moved(&self) -> Option<&str> {
        match self.kind {
            SkillKind::Insert | SkillKind::Screw | SkillKind::Shift | SkillKind::Unscrew => {
                self.other.as_deref()
            }
            _ => self.target.as_deref(),
        }
    }

    /// The part it is moved onto, into or within (none for Grasp and Release).
    pub fn onto(&self) -> Option<&str> {
        match self.kind {
            SkillKind::Insert | SkillKind::Screw | SkillKind::Shift | SkillKind::Unscrew => {
                self.target.as_deref()
            }
            _ => None,
        }
    }
}

/// The robot cell: its arms by name, main arm first.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Cell {
    /// Arm names; the thesis's cell is `["left", "right"]` with `left` the main arm.
    pub arms: Vec<String>,
}

impl Cell {
    /// A cell of `n` arms: `left`, `right`, then `arm3`, `arm4` …; one arm is `arm`.
    pub fn with_arms(n: usize) -> Self {
        let arms = match n {
            1 => vec!["arm".to_string()],
            _ => (0..n)
                .map(|i| match i {
                    0 => "left".to_string(),
                    1 => "right".to_string(),
                    k => format!("arm{}", k + 1),
                })
                .collect(),
        };
        Cell { arms }
    }
}

/// The column names of the thesis's skill tables.
pub const COLUMNS: [&str; 7] = [
    "#",
    "Skill",
    "Arm",
    "Target",
    "Other target",
    "Action",
    "Snapshot",
];

/// One skill as table cells.
pub fn cells(s: &Skill) -> [String; 7] {
    [
        s.index.to_string(),
        s.kind.name().to_string(),
        s.arm_name.clone().unwrap_or_default(),
        s.target.clone().unwrap_or_default(),
        s.other.clone().unwrap_or_default(),
        s.label.clone().unwrap_or_default(),
        s.snapshot.clone().unwrap_or_default(),
    ]
}
