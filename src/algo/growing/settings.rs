//! Conversions between the project's [`GrowthSettings`] (what the user chose, without the
//! scene-dependent GSD) and [`GrowingParams`] (what one growth run takes).

use super::{ColourRule, GrowingParams, NormalReference};
use crate::model::GrowthSettings;

impl GrowingParams {
    /// The parameters of a run over a scene of ground sampling distance `gsd_m` (other
    /// fields keep their defaults: every seeded class grows, no wave limit).
    pub fn from_settings(settings: &GrowthSettings, gsd_m: f32) -> Self {
        Self {
            gsd_m,
            radius_gsd_factor: settings.radius_gsd,
            max_normal_angle_deg: settings.normal_angle_deg,
            max_plane_angle_deg: settings.plane_angle_deg,
            max_delta_e: settings.delta_e,
            normal_reference: if settings.global_normal {
                NormalReference::Global
            } else {
                NormalReference::Local
            },
            colour: if settings.seed002_criteria {
                ColourRule::Threshold
            } else {
                ColourRule::Contrast
            },
            ..Self::default()
        }
    }

    /// The user-facing settings of these parameters (drops the GSD, class filter and wave
    /// limit).
    pub fn settings(&self) -> GrowthSettings {
        GrowthSettings {
            radius_gsd: self.radius_gsd_factor,
            normal_angle_deg: self.max_normal_angle_deg,
            plane_angle_deg: self.max_plane_angle_deg,
            delta_e: self.max_delta_e,
            global_normal: self.normal_reference == NormalReference::Global,
            seed002_criteria: self.colour == ColourRule::Threshold,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn project_defaults_are_the_growing_defaults_and_convert_both_ways() {
        assert_eq!(
            GrowingParams::default().settings(),
            GrowthSettings::default()
        );
        let settings = GrowthSettings {
            radius_gsd: 3.0,
            normal_angle_deg: 15.0,
            plane_angle_deg: 25.0,
            delta_e: 8.0,
            global_normal: true,
            seed002_criteria: true,
        };
        let params = GrowingParams::from_settings(&settings, 0.004);
        assert_eq!(params.gsd_m, 0.004);
        assert!((params.radius_m() - 0.012).abs() < 1e-6);
        assert_eq!(params.normal_reference, NormalReference::Global);
        assert_eq!(params.colour, ColourRule::Threshold);
        assert_eq!(params.settings(), settings);
    }
}
