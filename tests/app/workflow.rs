//! The whole job on the demo scene: open it, prompt a lichen patch with a click, accept,
//! propagate to completion, undo back exactly, redo, save and reopen the project, and
//! snapshots of each state.

use std::time::Duration;

use ashlar::algo::segment::edit::{components, squared_distance_to_outside};
use ashlar::io::mask_png::read_mask_png;
use ashlar::model::labels::class_id;
use ashlar::model::{Mask, PointLabels};
use egui::{Event, Modifiers, PointerButton, Pos2};
use egui_kittest::kittest::Queryable;

use super::support::{self, run_until};

/// The pixel deepest inside the largest lichen patch of a ground-truth class mask, and
/// that patch's mask.
fn deepest_lichen_pixel(truth: &Mask) -> Option<([f32; 2], Mask, usize)> {
    let comps = components(truth);
    let largest = comps
        .sizes
        .iter()
        .enumerate()
        .max_by_key(|(_, size)| **size)
        .map(|(k, _)| k as u32 + 1)?;
    let patch = Mask::from_fn(truth.width(), truth.height(), |x, y| {
        comps.labels[(y * truth.width() + x) as usize] == largest
    });
    let depth = squared_distance_to_outside(&patch);
    let (best, d) = depth.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1))?;
    let w = truth.width() as usize;
    let pixel = [(best % w) as f32 + 0.5, (best / w) as f32 + 0.5];
    Some((pixel, patch, *d as usize))
}

fn click(harness: &egui_kittest::Harness<'static, ashlar::ui::AshlarApp>, pos: Pos2) {
    harness.event(Event::PointerMoved(pos));
    for pressed in [true, false] {
        harness.event(Event::PointerButton {
            pos,
            button: PointerButton::Primary,
            pressed,
            modifiers: Modifiers::NONE,
        });
    }
}

#[test]
fn prompt_accept_propagate_and_undo_on_the_demo_scene() {
    let dir = support::temp_dir("workflow");
    let demo_dir = dir.join("demo");
    let mut harness = support::harness(support::options(Some(demo_dir.clone())));
    support::open_demo(&mut harness);
    let (images, points) = {
        let ws = harness.state().workspace().unwrap();
        (
            ws.scene().images.len(),
            ws.scene().cloud.as_ref().unwrap().len(),
        )
    };
    assert_eq!((images, points), (4, 30_000));
    support::snapshot(&mut harness, "demo_loaded");

    // Pick the photo whose largest lichen patch is deepest (easiest to click inside).
    let stems: Vec<String> = harness
        .state()
        .workspace()
        .unwrap()
        .scene()
        .images
        .iter()
        .map(|i| i.key().to_owned())
        .collect();
    let (image, (pixel, patch, _)) = stems
        .iter()
        .enumerate()
        .filter_map(|(k, stem)| {
            let truth = read_mask_png(
                &demo_dir.join(format!("gt/masks/{stem}.png")),
                Some(class_id::LICHEN),
            )
            .ok()?;
            deepest_lichen_pixel(&truth).map(|found| (k, found))
        })
        .max_by_key(|(_, (_, _, depth))| *depth)
        .expect("the demo has lichen patches");
    harness
        .get_by_label(&format!("photo {}", stems[image]))
        .click();
    harness.run_steps(4);
    assert_eq!(harness.state().workspace().unwrap().current_image(), image);

    // Class number keys: 1 is the palette's first class (stone), 2 the second (lichen).
    harness.key_press(egui::Key::Num1);
    harness.run_steps(2);
    assert_eq!(
        harness.state().workspace().unwrap().active_class(),
        class_id::STONE
    );
    harness.key_press(egui::Key::Num2);
    harness.run_steps(2);
    assert_eq!(
        harness.state().workspace().unwrap().active_class(),
        class_id::LICHEN
    );

    let pos = harness
        .state()
        .workspace()
        .unwrap()
        .screen_pos_of_pixel(pixel)
        .unwrap();
    click(&harness, pos);
    run_until(
        &mut harness,
        "the prompt mask",
        Duration::from_secs(60),
        |app| {
            app.workspace()
                .and_then(|w| w.prompt())
                .is_some_and(|p| p.pending.is_none() && p.has_mask())
        },
    );
    let mask = harness
        .state()
        .workspace()
        .unwrap()
        .prompt()
        .unwrap()
        .mask
        .clone()
        .unwrap();
    assert!(
        mask.get(pixel[0] as i64, pixel[1] as i64),
        "the mask covers the clicked pixel"
    );
    let iou = mask.iou(&patch);
    assert!(
        iou > 0.3,
        "prompt mask IoU with the true lichen patch: {iou}"
    );
    support::snapshot(&mut harness, "prompt_mask");

    harness.key_press(egui::Key::Enter);
    harness.run_steps(3);
    let before_propagation = harness.state().workspace().unwrap().document().clone();
    {
        let doc = harness.state().workspace().unwrap().document();
        let labels = &doc.annotations[image].as_ref().unwrap().classes;
        let lichen = labels
            .values
            .iter()
            .filter(|&&v| v == class_id::LICHEN)
            .count();
        assert_eq!(
            lichen,
            mask.area(),
            "accept writes exactly the mask as lichen"
        );
        assert!(doc.point_labels.class.iter().all(|&c| c == 0));
    }

    harness.key_press(egui::Key::G);
    harness.run_steps(2);
    assert!(harness.state().workspace().unwrap().propagation().running());
    run_until(
        &mut harness,
        "propagation",
        Duration::from_secs(300),
        |app| app.workspace().is_some_and(|w| !w.propagation().running()),
    );
    let ws = harness.state().workspace().unwrap();
    assert_eq!(ws.propagation().error, None);
    let summary = ws.propagation().summary.clone().unwrap();
    let lichen = summary
        .rows
        .iter()
        .find(|r| r.class == class_id::LICHEN)
        .unwrap();
    assert!(lichen.from_images > 0, "{summary:?}");
    assert!(lichen.after_growing >= lichen.from_images, "{summary:?}");
    let labelled = ws
        .document()
        .point_labels
        .class
        .iter()
        .filter(|&&c| c == class_id::LICHEN)
        .count();
    assert_eq!(labelled, lichen.after_growing);
    let propagated = ws.document().clone();
    support::snapshot(&mut harness, "propagated");

    // Undo the propagation: the point labels are exactly the ones before it, and its
    // Table 2 goes with it.
    harness.key_press_modifiers(Modifiers::COMMAND, egui::Key::Z);
    harness.run_steps(2);
    assert_eq!(
        harness.state().workspace().unwrap().document(),
        &before_propagation
    );
    assert_eq!(
        harness.state().workspace().unwrap().propagation().summary,
        None,
        "the undone run's Table 2 is not shown"
    );
    // Undo the accept: the photo is unlabeled again; redo brings it back.
    harness.key_press_modifiers(Modifiers::COMMAND, egui::Key::Z);
    harness.run_steps(2);
    let doc = harness.state().workspace().unwrap().document().clone();
    assert!(!doc.is_labeled(image));
    assert_eq!(doc.point_labels, PointLabels::unlabeled(points));
    harness.key_press_modifiers(Modifiers::COMMAND | Modifiers::SHIFT, egui::Key::Z);
    harness.run_steps(2);
    assert_eq!(
        harness.state().workspace().unwrap().document(),
        &before_propagation
    );
    harness.key_press_modifiers(Modifiers::COMMAND | Modifiers::SHIFT, egui::Key::Z);
    harness.run_steps(2);
    assert_eq!(harness.state().workspace().unwrap().document(), &propagated);
    assert_eq!(
        harness.state().workspace().unwrap().propagation().summary,
        Some(summary),
        "redo shows the run's Table 2 again"
    );

    // "Photo annotated in part" marks the labelled photo partial, as an undoable edit.
    harness.get_by_label("Photo annotated in part").click();
    harness.run_steps(2);
    assert!(
        harness
            .state()
            .workspace()
            .unwrap()
            .document()
            .is_partial(image)
    );
    harness.key_press_modifiers(Modifiers::COMMAND, egui::Key::Z);
    harness.run_steps(2);
    assert_eq!(harness.state().workspace().unwrap().document(), &propagated);

    super::project::save_and_reopen(&mut harness, &dir, &propagated);
    let _ = std::fs::remove_dir_all(&dir);
}
