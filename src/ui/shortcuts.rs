//! Every keyboard shortcut in one table, used both by the key handler and by the F1
//! overlay that lists them (so the two cannot disagree).
//!
//! The choices follow what CVAT and X-AnyLabeling users know: D / A (and Page Down / Up)
//! for the next / previous photo, number keys for classes, Enter to accept and Esc to
//! cancel a mask, Ctrl+Z / Ctrl+Shift+Z for undo / redo. While the pointer is over the 3D
//! view, W A S D fly the camera instead.

use egui::{Key, KeyboardShortcut, Modifiers};

/// Something a key can do.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Action {
    /// Next photo.
    NextImage,
    /// Previous photo.
    PreviousImage,
    /// SAM point prompts (left click positive, right click negative).
    ToolPoints,
    /// SAM box prompt (drag).
    ToolBox,
    /// Brush (adds to the mask).
    ToolBrush,
    /// Eraser (removes from the mask).
    ToolEraser,
    /// Polygon lasso (adds; Shift cuts).
    ToolLasso,
    /// Pan only.
    ToolPan,
    /// Next candidate mask.
    CycleMask,
    /// Fill the mask's holes.
    FillHoles,
    /// Smaller brush.
    BrushSmaller,
    /// Larger brush.
    BrushLarger,
    /// Accept the mask as the active class.
    Accept,
    /// Drop the mask in progress.
    Cancel,
    /// Undo.
    Undo,
    /// Redo.
    Redo,
    /// Save the project.
    Save,
    /// Save the project under a new name.
    SaveAs,
    /// Open a scene or project.
    Open,
    /// Run propagation.
    Propagate,
    /// Put the 3D view at the current photo's camera.
    LookThroughPhoto,
    /// Show or hide the mask overlay.
    ToggleMasks,
    /// Show or hide the projected cloud points.
    TogglePoints,
    /// Frame the whole scene in the 3D view.
    FrameScene,
    /// Show or hide this list.
    Help,
}

/// One row of the table.
#[derive(Clone, Copy, Debug)]
pub struct Shortcut {
    /// What it does.
    pub action: Action,
    /// The keys, most specific first.
    pub keys: &'static [KeyboardShortcut],
    /// The overlay's description.
    pub help: &'static str,
}

const fn key(k: Key) -> KeyboardShortcut {
    KeyboardShortcut::new(Modifiers::NONE, k)
}

const fn cmd(k: Key) -> KeyboardShortcut {
    KeyboardShortcut::new(Modifiers::COMMAND, k)
}

const fn cmd_shift(k: Key) -> KeyboardShortcut {
    KeyboardShortcut::new(
        Modifiers {
            alt: false,
            ctrl: false,
            shift: true,
            mac_cmd: false,
            command: true,
        },
        k,
    )
}

/// The table, in the order the overlay lists it. Shortcuts with more modifiers come
/// before those with fewer on the same key (egui ignores extra Shift when matching).
pub const SHORTCUTS: &[Shortcut] = &[
    Shortcut {
        action: Action::Redo,
        keys: &[cmd_shift(Key::Z), cmd(Key::Y)],
        help: "redo",
    },
    Shortcut {
        action: Action::Undo,
        keys: &[cmd(Key::Z)],
        help: "undo (inside a mask: step back)",
    },
    Shortcut {
        action: Action::SaveAs,
        keys: &[cmd_shift(Key::S)],
        help: "save the project as…",
    },
    Shortcut {
        action: Action::Save,
        keys: &[cmd(Key::S)],
        help: "save the project",
    },
    Shortcut {
        action: Action::Open,
        keys: &[cmd(Key::O)],
        help: "open a scene or project",
    },
    Shortcut {
        action: Action::NextImage,
        keys: &[key(Key::D), key(Key::PageDown)],
        help: "next photo",
    },
    Shortcut {
        action: Action::PreviousImage,
        keys: &[key(Key::A), key(Key::PageUp)],
        help: "previous photo",
    },
    Shortcut {
        action: Action::ToolPoints,
        keys: &[key(Key::P)],
        help: "point prompts: left click object, right click background",
    },
    Shortcut {
        action: Action::ToolBox,
        keys: &[key(Key::B)],
        help: "box prompt: drag a box",
    },
    Shortcut {
        action: Action::ToolBrush,
        keys: &[key(Key::R)],
        help: "brush: paint into the mask",
    },
    Shortcut {
        action: Action::ToolEraser,
        keys: &[key(Key::E)],
        help: "eraser: paint out of the mask",
    },
    Shortcut {
        action: Action::ToolLasso,
        keys: &[key(Key::L)],
        help: "lasso: click vertices, double click closes (Shift cuts)",
    },
    Shortcut {
        action: Action::ToolPan,
        keys: &[key(Key::V)],
        help: "pan and zoom only",
    },
    Shortcut {
        action: Action::CycleMask,
        keys: &[key(Key::Tab)],
        help: "next candidate mask",
    },
    Shortcut {
        action: Action::FillHoles,
        keys: &[key(Key::H)],
        help: "fill holes in the mask",
    },
    Shortcut {
        action: Action::BrushSmaller,
        keys: &[key(Key::OpenBracket)],
        help: "smaller brush",
    },
    Shortcut {
        action: Action::BrushLarger,
        keys: &[key(Key::CloseBracket)],
        help: "larger brush",
    },
    Shortcut {
        action: Action::Accept,
        keys: &[key(Key::Enter)],
        help: "accept the mask as the active class",
    },
    Shortcut {
        action: Action::Cancel,
        keys: &[key(Key::Escape)],
        help: "cancel the mask",
    },
    Shortcut {
        action: Action::Propagate,
        keys: &[key(Key::G)],
        help: "propagate labels into 3D and grow",
    },
    Shortcut {
        action: Action::ToggleMasks,
        keys: &[key(Key::M)],
        help: "show / hide masks",
    },
    Shortcut {
        action: Action::TogglePoints,
        keys: &[key(Key::O)],
        help: "show / hide projected cloud points",
    },
    Shortcut {
        action: Action::FrameScene,
        keys: &[key(Key::F)],
        help: "3D view: frame the whole scene",
    },
    Shortcut {
        action: Action::LookThroughPhoto,
        keys: &[key(Key::C)],
        help: "3D view: look through the current photo's camera",
    },
    Shortcut {
        action: Action::Help,
        keys: &[key(Key::F1), key(Key::Questionmark)],
        help: "show / hide this list",
    },
];

/// Keys of the classes 1–9 (pick the n-th class of the palette after "unlabeled").
pub const CLASS_KEYS: [Key; 9] = [
    Key::Num1,
    Key::Num2,
    Key::Num3,
    Key::Num4,
    Key::Num5,
    Key::Num6,
    Key::Num7,
    Key::Num8,
    Key::Num9,
];

/// What the keyboard asked for this frame, in table order (keys are consumed). Class
/// keys come back as `Err(n)` with `n` in 1..=9.
pub fn pressed(input: &mut egui::InputState) -> Vec<Result<Action, usize>> {
    let mut out = Vec::new();
    for row in SHORTCUTS {
        if row.keys.iter().any(|k| input.consume_shortcut(k)) {
            out.push(Ok(row.action));
        }
    }
    for (n, k) in CLASS_KEYS.iter().enumerate() {
        if input.consume_key(Modifiers::NONE, *k) {
            out.push(Err(n + 1));
        }
    }
    out
}

/// The overlay's text for one row ("Ctrl+Shift+Z / Ctrl+Y").
pub fn describe_keys(ctx: &egui::Context, row: &Shortcut) -> String {
    row.keys
        .iter()
        .map(|k| ctx.format_shortcut(k))
        .collect::<Vec<_>>()
        .join(" / ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_key_is_bound_twice() {
        let mut seen: Vec<KeyboardShortcut> = Vec::new();
        for row in SHORTCUTS {
            for k in row.keys {
                assert!(!seen.contains(k), "{k:?} bound twice");
                seen.push(*k);
            }
        }
        for k in CLASS_KEYS {
            assert!(!seen.iter().any(|s| s.logical_key == k));
        }
    }
}
