//! The class palette: pick the class the next accepted mask gets (keys 1–9).

use crate::model::LabelSet;

/// Shows the classes as selectable rows with their colour; a click makes one active.
pub fn ui(ui: &mut egui::Ui, labels: &LabelSet, active: &mut u16) {
    ui.heading("Classes");
    let mut number = 0;
    for class in &labels.classes {
        let key = if class.id == 0 {
            "·".to_owned()
        } else {
            number += 1;
            if number <= 9 {
                number.to_string()
            } else {
                " ".into()
            }
        };
        ui.horizontal(|ui| {
            let (rect, _) = ui.allocate_exact_size(egui::vec2(14.0, 14.0), egui::Sense::hover());
            let [r, g, b] = class.color;
            ui.painter()
                .rect_filled(rect, 3.0, egui::Color32::from_rgb(r, g, b));
            let name = if class.id == 0 {
                "unlabeled (erase)".to_owned()
            } else if class.is_object {
                format!("{} (objects)", class.name)
            } else {
                class.name.clone()
            };
            if ui
                .selectable_label(*active == class.id, format!("{key}  {name}"))
                .clicked()
            {
                *active = class.id;
            }
        });
    }
}

/// The class of number key `n` (1-based, classes after "unlabeled" in palette order).
pub fn class_for_key(labels: &LabelSet, n: usize) -> Option<u16> {
    labels
        .classes
        .iter()
        .filter(|c| c.id != 0)
        .nth(n.checked_sub(1)?)
        .map(|c| c.id)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::labels::class_id;

    #[test]
    fn number_keys_skip_unlabeled() {
        let labels = LabelSet::heritage_default();
        assert_eq!(class_for_key(&labels, 1), Some(class_id::STONE));
        assert_eq!(class_for_key(&labels, 2), Some(class_id::LICHEN));
        assert_eq!(class_for_key(&labels, 8), Some(class_id::GLASS));
        assert_eq!(class_for_key(&labels, 9), None);
        assert_eq!(class_for_key(&labels, 0), None);
    }
}
