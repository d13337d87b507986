//! Classes, instances and the heritage default palette.
//!
//! ASPRS codes follow the LAS 1.4 specification (table "ASPRS Standard Point Classes"):
//! 1 unclassified, 3 low vegetation, 6 building; 64–255 are user definable, which is where
//! the heritage anomaly classes go.

use serde::{Deserialize, Serialize};

/// Where a point's label came from (stored as `source` in the annotated PLY).
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize,
)]
#[repr(u8)]
pub enum LabelSource {
    /// Not labeled.
    #[default]
    None = 0,
    /// Projected from an image mask.
    Projected = 1,
    /// Added by region growing.
    Grown = 2,
    /// Set by hand in 3D.
    Manual = 3,
}

impl LabelSource {
    /// Decodes the PLY/LAS byte; unknown values are `None`.
    pub fn from_u8(value: u8) -> Option<Self> {
        match value {
            0 => Some(Self::None),
            1 => Some(Self::Projected),
            2 => Some(Self::Grown),
            3 => Some(Self::Manual),
            _ => None,
        }
    }
}

/// One semantic class.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LabelClass {
    /// Class id as written in masks and clouds (0 is reserved for "unlabeled").
    pub id: u16,
    /// Human-readable name.
    pub name: String,
    /// Display colour (sRGB).
    pub color: [u8; 3],
    /// LAS classification code written on export.
    pub asprs_code: u8,
    /// Whether members are countable objects that get instance ids (e.g. merlons).
    #[serde(default)]
    pub is_object: bool,
}

/// An object instance (e.g. one merlon).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Instance {
    /// Instance id (0 is reserved for "none").
    pub id: u32,
    /// The class the instance belongs to.
    pub class: u16,
    /// Optional name shown in tables.
    #[serde(default)]
    pub name: String,
}

/// The classes of a scene or project.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LabelSet {
    /// Classes in display order; ids are unique.
    pub classes: Vec<LabelClass>,
}

/// Class ids of the heritage default palette, shared by the demo scene and the tests.
pub mod class_id {
    /// No label.
    pub const UNLABELED: u16 = 0;
    /// Sound stone / background.
    pub const STONE: u16 = 1;
    /// Lichens.
    pub const LICHEN: u16 = 2;
    /// Encrusted elements.
    pub const ENCRUSTATION: u16 = 3;
    /// Unwanted vegetation.
    pub const VEGETATION: u16 = 4;
    /// Healing material (mortar repairs).
    pub const HEALING: u16 = 5;
    /// Cracks.
    pub const CRACK: u16 = 6;
    /// Merlons (object class).
    pub const MERLON: u16 = 7;
    /// Glass (seed 001).
    pub const GLASS: u16 = 8;
}

/// One palette entry.
fn class(id: u16, name: &str, color: [u8; 3], asprs_code: u8, is_object: bool) -> LabelClass {
    LabelClass {
        id,
        name: name.to_owned(),
        color,
        asprs_code,
        is_object,
    }
}

/// Class ids of the building palette (seed 001's safety-related assets), used by the scan
/// demo and its tests.
pub mod building_class_id {
    /// Walls (and window reveals).
    pub const WALL: u16 = 1;
    /// Floors and the ground outside.
    pub const FLOOR: u16 = 2;
    /// Ceilings.
    pub const CEILING: u16 = 3;
    /// Window frames.
    pub const WINDOW_FRAME: u16 = 4;
    /// Doors (object class; a door's glass panel is part of it).
    pub const DOOR: u16 = 5;
    /// Boards: notice boards, whiteboards (object class).
    pub const BOARD: u16 = 6;
    /// Signs (object class).
    pub const SIGN: u16 = 7;
    /// Window glass (object class: one instance per pane), the heritage palette's id.
    pub const GLASS: u16 = super::class_id::GLASS;
    /// Whatever lies outside the building (seen through the windows).
    pub const EXTERIOR: u16 = 9;
}

impl LabelSet {
    /// The building palette of scanner scenes (seed 001): structure, windows, doors,
    /// boards and signs.
    pub fn building_default() -> Self {
        use building_class_id::*;
        Self {
            classes: vec![
                class(0, "unlabeled", [128, 128, 128], 1, false),
                class(WALL, "wall", [200, 200, 190], 6, false),
                class(FLOOR, "floor", [140, 110, 80], 64, false),
                class(CEILING, "ceiling", [235, 235, 245], 65, false),
                class(WINDOW_FRAME, "window frame", [90, 90, 200], 66, true),
                class(DOOR, "door", [180, 100, 40], 67, true),
                class(BOARD, "board", [40, 160, 70], 68, true),
                class(SIGN, "sign", [220, 40, 40], 70, true),
                class(GLASS, "glass", [120, 230, 240], 69, true),
                class(EXTERIOR, "exterior", [150, 150, 150], 71, false),
            ],
        }
    }

    /// The heritage palette: stone, the four anomaly classes of seed 002, cracks, merlons
    /// (seed 000) and glass (seed 001).
    pub fn heritage_default() -> Self {
        use class_id::*;
        Self {
            classes: vec![
                class(UNLABELED, "unlabeled", [128, 128, 128], 1, false),
                class(STONE, "stone", [196, 180, 150], 6, false),
                class(LICHEN, "lichen", [255, 200, 0], 64, false),
                class(ENCRUSTATION, "encrusted element", [230, 60, 200], 65, false),
                class(VEGETATION, "unwanted vegetation", [40, 200, 60], 3, false),
                class(HEALING, "healing material", [40, 150, 255], 66, false),
                class(CRACK, "crack", [220, 30, 30], 67, false),
                class(MERLON, "merlon", [255, 120, 40], 68, true),
                class(GLASS, "glass", [120, 230, 240], 69, false),
            ],
        }
    }

    /// The class with this id.
    pub fn get(&self, id: u16) -> Option<&LabelClass> {
        self.classes.iter().find(|c| c.id == id)
    }

    /// Whether `id` names a class of this set.
    pub fn contains(&self, id: u16) -> bool {
        self.get(id).is_some()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_palette_has_unique_ids_and_valid_asprs_codes() {
        let set = LabelSet::heritage_default();
        let mut ids: Vec<u16> = set.classes.iter().map(|c| c.id).collect();
        ids.dedup();
        assert_eq!(ids.len(), set.classes.len());
        // ASPRS 2..=63 other than the ones we use on purpose are reserved/standard meanings.
        for c in &set.classes {
            assert!(
                matches!(c.asprs_code, 1 | 3 | 6 | 64..=255),
                "{}: {}",
                c.name,
                c.asprs_code
            );
        }
        assert!(set.get(class_id::MERLON).is_some_and(|c| c.is_object));
    }

    #[test]
    fn shipped_classes_json_is_the_default_palette() {
        // assets/classes.json is the starting point users copy for `--classes`.
        let text = include_str!("../../assets/classes.json");
        let shipped: LabelSet = serde_json::from_str(text).unwrap();
        assert_eq!(shipped, LabelSet::heritage_default());
    }
}
