//! Colour tables the shaders index: the class palette by class id.

use super::gpu_types::pack_rgba;
use crate::model::LabelSet;

/// Grey for ids the label set does not name.
const UNKNOWN: [u8; 4] = [128, 128, 128, 255];

/// One packed RGBA8 colour per class id from 0 to the largest id of `labels`.
pub fn class_palette(labels: &LabelSet) -> Vec<u32> {
    let max_id = labels.classes.iter().map(|c| c.id).max().unwrap_or(0);
    let mut table = vec![pack_rgba(UNKNOWN); usize::from(max_id) + 1];
    for class in &labels.classes {
        let [r, g, b] = class.color;
        table[usize::from(class.id)] = pack_rgba([r, g, b, 255]);
    }
    table
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::labels::class_id;

    #[test]
    fn palette_is_indexed_by_class_id_with_red_in_the_low_byte() {
        let set = LabelSet::heritage_default();
        let table = class_palette(&set);
        assert_eq!(table.len(), usize::from(class_id::GLASS) + 1);
        // Lichen is (255, 200, 0) in the heritage palette.
        assert_eq!(table[usize::from(class_id::LICHEN)], 0xFF00_C8FF);
    }
}
