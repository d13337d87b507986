//! Growth's colour criterion (SPEC §4.4 c): a candidate joins a class when its colour is
//! closer to the class than to what surrounds the class.
//!
//! A threshold on ΔE alone floods low-contrast patches (grey-green lichen on grey stone
//! sits within ΔE 10–12 of it) and starves textured ones. So each growing class gets
//! colour models in CIELAB, each a small mixture of isotropic Gaussians fitted by k-means:
//! - the *class* model, from the class's trusted seeds (projected labels of a clear
//!   margin);
//! - the *surround* model, from the points around those seeds that are known not to be
//!   the class: those the photos' evidence keeps from growing (seen as none of the
//!   classes) and the trusted seeds of the other classes;
//! - the *elsewhere* model, from such points over the whole cloud.
//!
//! A colour passes when the class explains it [`LIKELIHOOD_RATIO`] times better than the
//! surround and [`ELSEWHERE_RATIO`] times better than elsewhere (mixture likelihoods), and it lies within [`REACH`]
//! standard deviations of a class centre (a colour far from both models is no evidence for
//! the class). The elsewhere model is what stops growth that has travelled away from its
//! seeds, onto stone of a tone the surround never sampled: a colour far from both the
//! class and its surround passes the ratio on the tails alone. A class with no surround
//! samples (no complete photo, or nothing around it) passes on the reach and elsewhere
//! alone. Seeds that are wrong (stone-coloured seeds of a lichen class among stone) give
//! a class model that explains the stone no better than its surround does, and nothing
//! passes.

use crate::algo::color::{Lab, delta_e76_squared};

/// How many times better the class must explain a colour than its surround.
pub const LIKELIHOOD_RATIO: f32 = 4.0;

/// How many times better the class must explain a colour than the cloud elsewhere: at
/// all, since the elsewhere model mixes tones from all over the cloud and a low-contrast
/// class sits within ΔE 10 of some of them.
pub const ELSEWHERE_RATIO: f32 = 1.0;

/// Room left for rounding when a likelihood ratio is decided from the bounds of its log
/// densities.
const BOUND_SLACK: f32 = 1e-3;

/// Largest distance to a class centre, in that centre's standard deviations.
pub const REACH: f32 = 3.0;

/// Smallest standard deviation a centre is taken to have (ΔE per channel), for classes of
/// one flat colour and sensor noise.
pub const MIN_SIGMA: f32 = 1.5;

/// Most centres of a model.
const MAX_CENTRES: usize = 4;

/// Samples per centre, at least: a few samples get one centre, their mean.
const SAMPLES_PER_CENTRE: usize = 64;

/// Lloyd iterations of the k-means.
const ITERATIONS: usize = 12;

/// Fewest samples a centre must hold to stay: a few mislabelled samples (see-through
/// points, a mask's stray pixels) must not become a colour of the class, while a patch of
/// its own look keeps one.
const MIN_MEMBERS: usize = 48;

/// One mixture component.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Centre {
    mean: Lab,
    /// Variance per channel.
    var: f32,
    /// `ln(weight) − 1.5 ln(2π var)`: the log density's constant.
    log_norm: f32,
}

/// A colour distribution as a few isotropic Gaussians.
#[derive(Clone, Debug, PartialEq)]
pub struct ColourModel {
    centres: Vec<Centre>,
    /// `ln(centres)`: how far the log density can lie above its largest term.
    spread: f32,
}

impl ColourModel {
    /// The model of `samples` with up to [`MAX_CENTRES`] centres, one per
    /// [`SAMPLES_PER_CENTRE`] samples (farthest-first seeding from the mean, then Lloyd
    /// iterations: deterministic); centres holding under [`MIN_MEMBERS`] samples are
    /// dropped and their samples go to the others. `None` without samples.
    pub fn fit(samples: &[Lab]) -> Option<Self> {
        let mean = mean_of(samples.iter().copied())?;
        let mut means = vec![mean];
        let most = MAX_CENTRES.min(samples.len() / SAMPLES_PER_CENTRE).max(1);
        while means.len() < most {
            let farthest = samples
                .iter()
                .copied()
                .max_by(|a, b| nearest2(&means, *a).total_cmp(&nearest2(&means, *b)))?;
            if nearest2(&means, farthest) < 9.0 * MIN_SIGMA * MIN_SIGMA {
                break;
            }
            means.push(farthest);
        }
        let min_members = MIN_MEMBERS.min(samples.len());
        let assign = |means: &[Lab]| {
            let mut members = vec![Vec::new(); means.len()];
            for &s in samples {
                members[nearest_index(means, s)].push(s);
            }
            members
        };
        for iteration in 0..ITERATIONS {
            let members = assign(&means);
            // Small clusters go once the centres have settled; their samples join the
            // others at the next assignment.
            let floor = if iteration + 2 >= ITERATIONS {
                min_members
            } else {
                1
            };
            means = members
                .iter()
                .filter(|m| m.len() >= floor)
                .filter_map(|m| mean_of(m.iter().copied()))
                .collect();
            if means.is_empty() {
                means.push(mean);
            }
        }
        let members = assign(&means);
        let total = samples.len() as f32;
        let centres: Vec<Centre> = means
            .iter()
            .zip(&members)
            .map(|(&mean, m)| {
                let var = (m.iter().map(|&s| delta_e76_squared(s, mean)).sum::<f32>()
                    / (3.0 * m.len() as f32))
                    .max(MIN_SIGMA * MIN_SIGMA);
                let weight = m.len() as f32 / total;
                Centre {
                    mean,
                    var,
                    log_norm: weight.ln() - 1.5 * (std::f32::consts::TAU * var).ln(),
                }
            })
            .collect();
        let spread = (centres.len() as f32).ln();
        Some(Self { centres, spread })
    }

    /// The log density of `lab` under the mixture.
    pub fn log_density(&self, lab: Lab) -> f32 {
        // log Σ exp(terms), taken around the largest term.
        let max = self.largest_term(lab);
        max + self.terms(lab).map(|t| (t - max).exp()).sum::<f32>().ln()
    }

    /// Each centre's log density term at `lab`.
    fn terms(&self, lab: Lab) -> impl Iterator<Item = f32> + Clone + '_ {
        self.centres
            .iter()
            .map(move |c| c.log_norm - delta_e76_squared(lab, c.mean) / (2.0 * c.var))
    }

    /// The largest term: the log density lies between it and it plus `ln(centres)`.
    fn largest_term(&self, lab: Lab) -> f32 {
        self.terms(lab).fold(f32::NEG_INFINITY, f32::max)
    }

    /// The squared distance from `lab` to the nearest centre in that centre's standard
    /// deviations.
    pub fn mahalanobis2(&self, lab: Lab) -> f32 {
        self.centres
            .iter()
            .map(|c| delta_e76_squared(lab, c.mean) / c.var)
            .fold(f32::INFINITY, f32::min)
    }
}

/// One growing class's colour criterion.
#[derive(Clone, Debug, PartialEq)]
pub struct ClassColour {
    class: ColourModel,
    surround: Option<ColourModel>,
    elsewhere: Option<ColourModel>,
}

impl ClassColour {
    /// The criterion of a class with these models (see the module docs).
    pub fn new(
        class: ColourModel,
        surround: Option<ColourModel>,
        elsewhere: Option<ColourModel>,
    ) -> Self {
        Self {
            class,
            surround,
            elsewhere,
        }
    }

    /// Whether `lab` speaks against the class: the surround explains it
    /// [`LIKELIHOOD_RATIO`] times better, or, for a class with no surround, it lies beyond
    /// the reach. A projected label growth does not trust is taken back only then: a
    /// colour that fits both models, or neither (a lit face of a class seeded in shade),
    /// leaves the photos' word standing, and so does one that only the elsewhere model
    /// explains (a label is taken back on the evidence around its class, not on the look
    /// of the cloud at large).
    pub fn contradicts(&self, lab: Lab) -> bool {
        match &self.surround {
            Some(surround) => {
                surround.log_density(lab) - self.class.log_density(lab) >= LIKELIHOOD_RATIO.ln()
            }
            None => beyond(self.class.mahalanobis2(lab), REACH * REACH),
        }
    }

    /// The class model's log density at `lab`.
    pub fn class_log_density(&self, lab: Lab) -> f32 {
        self.class.log_density(lab)
    }

    /// Whether this class explains `lab` [`LIKELIHOOD_RATIO`] times better than a class
    /// of log density `other_log_density` there, `lab` lying within its reach.
    pub fn explains_better(&self, lab: Lab, other_log_density: f32) -> bool {
        !beyond(self.class.mahalanobis2(lab), REACH * REACH)
            && self.class.log_density(lab) - other_log_density >= LIKELIHOOD_RATIO.ln()
    }

    /// Whether `lab` passes (see the module docs): `Some((m², confidence))`, its squared
    /// distance to the class in standard deviations (what ranks competing classes) and
    /// `1 − m / REACH`.
    pub fn judge(&self, lab: Lab) -> Option<(f32, f32)> {
        let m2 = self.class.mahalanobis2(lab);
        if beyond(m2, REACH * REACH) {
            return None;
        }
        // Each log density lies within its largest term and that plus `ln(centres)`: most
        // candidates are decided from those bounds, without an exponential or a logarithm,
        // and the rest from the densities themselves (the same decision either way).
        let own_max = self.class.largest_term(lab);
        let own = std::cell::OnceCell::new();
        let outdone = |other: &Option<ColourModel>, min_log_ratio: f32| {
            other.as_ref().is_some_and(|o| {
                let other_max = o.largest_term(lab);
                if own_max - (other_max + o.spread) >= min_log_ratio + BOUND_SLACK {
                    return false;
                }
                if own_max + self.class.spread - other_max < min_log_ratio - BOUND_SLACK {
                    return true;
                }
                let ratio = *own.get_or_init(|| self.class.log_density(lab)) - o.log_density(lab);
                ratio.is_nan() || ratio < min_log_ratio
            })
        };
        if outdone(&self.surround, LIKELIHOOD_RATIO.ln())
            || outdone(&self.elsewhere, ELSEWHERE_RATIO.ln())
        {
            return None;
        }
        Some((m2, 1.0 - m2.sqrt() / REACH))
    }
}

/// Whether `value` exceeds `limit`, or is NaN (a colour no model can place).
fn beyond(value: f32, limit: f32) -> bool {
    value.is_nan() || value > limit
}

fn nearest2(centres: &[Lab], lab: Lab) -> f32 {
    centres
        .iter()
        .map(|&c| delta_e76_squared(c, lab))
        .fold(f32::INFINITY, f32::min)
}

fn nearest_index(centres: &[Lab], lab: Lab) -> usize {
    (0..centres.len())
        .min_by(|&a, &b| {
            delta_e76_squared(centres[a], lab).total_cmp(&delta_e76_squared(centres[b], lab))
        })
        .unwrap_or(0)
}

fn mean_of(samples: impl Iterator<Item = Lab>) -> Option<Lab> {
    let (mut sum, mut n) = ([0.0f64; 3], 0usize);
    for s in samples {
        for a in 0..3 {
            sum[a] += f64::from(s[a]);
        }
        n += 1;
    }
    (n > 0).then(|| sum.map(|x| (x / n as f64) as f32))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::util::rng::SplitMix64;

    /// Samples around `centre` with per-channel noise of `sigma`.
    fn cloud_of(centre: Lab, sigma: f32, n: usize, rng: &mut SplitMix64) -> Vec<Lab> {
        (0..n)
            .map(|_| centre.map(|c| c + sigma * rng.gaussian() as f32))
            .collect()
    }

    /// Grey-green lichen ΔE ≈ 10 from grey stone, each with noise of 3: a threshold of
    /// ΔE 12 around the lichen mean takes most stone too; the contrast with the surround
    /// takes lichen and leaves stone.
    #[test]
    fn low_contrast_classes_separate_against_their_surround() {
        let mut rng = SplitMix64::new(2);
        let (stone, lichen) = ([55.0, 0.0, 4.0], [55.0, -7.0, 11.0]);
        let criterion = ClassColour::new(
            ColourModel::fit(&cloud_of(lichen, 2.0, 800, &mut rng)).unwrap(),
            ColourModel::fit(&cloud_of(stone, 2.0, 800, &mut rng)),
            None,
        );
        let test_stone = cloud_of(stone, 2.0, 2000, &mut rng);
        let test_lichen = cloud_of(lichen, 2.0, 2000, &mut rng);
        let passing = |s: &[Lab]| s.iter().filter(|&&l| criterion.judge(l).is_some()).count();
        assert!(
            passing(&test_lichen) > 1800,
            "lichen {}",
            passing(&test_lichen)
        );
        assert!(passing(&test_stone) < 40, "stone {}", passing(&test_stone));
        let by_threshold = test_stone
            .iter()
            .filter(|&&l| delta_e76_squared(l, lichen) < 144.0)
            .count();
        assert!(
            by_threshold > 1000,
            "a ΔE 12 threshold takes stone: {by_threshold}"
        );
    }

    /// Seeds of stone's colour labelled as another class pass nothing of the stone.
    #[test]
    fn wrong_seeds_that_match_their_surround_pass_nothing() {
        let mut rng = SplitMix64::new(3);
        let stone = [60.0, 1.0, 6.0];
        let criterion = ClassColour::new(
            ColourModel::fit(&cloud_of(stone, 4.0, 12, &mut rng)).unwrap(),
            ColourModel::fit(&cloud_of(stone, 4.0, 2000, &mut rng)),
            None,
        );
        let passed = cloud_of(stone, 4.0, 5000, &mut rng)
            .into_iter()
            .filter(|&l| criterion.judge(l).is_some())
            .count();
        assert!(passed < 5000 / 20, "{passed} of 5000 stone points pass");
    }

    /// A label of the surround's colour is contradicted, one of the class's is not, and
    /// one far from both models (the class in other light) keeps the photos' word; without
    /// a surround, the reach alone decides.
    #[test]
    fn labels_are_contradicted_only_by_the_surround_or_beyond_reach_without_one() {
        let mut rng = SplitMix64::new(5);
        let (stone, lichen, far) = ([60.0, 1.0, 6.0], [62.0, -12.0, 30.0], [62.0, -40.0, 70.0]);
        let class = ColourModel::fit(&cloud_of(lichen, 3.0, 600, &mut rng)).unwrap();
        let criterion = ClassColour::new(
            class.clone(),
            ColourModel::fit(&cloud_of(stone, 3.0, 600, &mut rng)),
            None,
        );
        assert!(criterion.contradicts(stone));
        assert!(!criterion.contradicts(lichen));
        assert!(!criterion.contradicts(far));
        let alone = ClassColour::new(class, None, None);
        assert!(alone.contradicts(far));
        assert!(!alone.contradicts(lichen));
    }

    /// Growth that travelled away from its seeds meets stone of a tone its surround never
    /// sampled: the ratio against the surround alone passes it on the tails, the model of
    /// what is known not to be the class elsewhere in the cloud stops it. That model does
    /// not take back a projected label of that tone: only the surround does.
    #[test]
    fn a_tone_known_elsewhere_stops_growth_but_takes_no_label_back() {
        let mut rng = SplitMix64::new(7);
        let (near_stone, far_stone, lichen) =
            ([55.0, 0.0, 2.0], [54.0, 1.0, 11.0], [50.0, -6.0, 12.0]);
        let class = ColourModel::fit(&cloud_of(lichen, 3.5, 600, &mut rng)).unwrap();
        let surround = ColourModel::fit(&cloud_of(near_stone, 2.0, 800, &mut rng));
        let elsewhere = ColourModel::fit(
            &[
                cloud_of(near_stone, 2.0, 1000, &mut rng),
                cloud_of(far_stone, 1.5, 1000, &mut rng),
            ]
            .concat(),
        );
        let local_only = ClassColour::new(class.clone(), surround.clone(), None);
        let criterion = ClassColour::new(class, surround, elsewhere);
        let far = cloud_of(far_stone, 1.5, 2000, &mut rng);
        let own = cloud_of(lichen, 2.0, 2000, &mut rng);
        let passing =
            |c: &ClassColour, s: &[Lab]| s.iter().filter(|&&l| c.judge(l).is_some()).count();
        assert!(
            passing(&local_only, &far) > 1000,
            "the surround alone passes {}",
            passing(&local_only, &far)
        );
        assert!(
            passing(&criterion, &far) < 100,
            "{}",
            passing(&criterion, &far)
        );
        assert!(
            passing(&criterion, &own) > 1700,
            "{}",
            passing(&criterion, &own)
        );
        assert!(!criterion.contradicts(far_stone));
    }

    /// Deciding from the bounds of the log densities gives the decisions of the densities
    /// themselves, for colours spread over and between the three models.
    #[test]
    fn judging_from_bounds_decides_as_the_densities_do() {
        let mut rng = SplitMix64::new(8);
        let (stone, far_stone, lichen) = ([55.0, 0.0, 2.0], [54.0, 1.0, 11.0], [50.0, -6.0, 12.0]);
        let class = ColourModel::fit(
            &[
                cloud_of(lichen, 3.0, 400, &mut rng),
                cloud_of(far_stone, 2.0, 100, &mut rng),
            ]
            .concat(),
        )
        .unwrap();
        let surround = ColourModel::fit(&cloud_of(stone, 2.0, 800, &mut rng)).unwrap();
        let elsewhere = ColourModel::fit(
            &[
                cloud_of(stone, 3.0, 600, &mut rng),
                cloud_of(far_stone, 1.5, 600, &mut rng),
            ]
            .concat(),
        )
        .unwrap();
        let criterion = ClassColour::new(
            class.clone(),
            Some(surround.clone()),
            Some(elsewhere.clone()),
        );
        let exact = |lab: Lab| {
            let own = class.log_density(lab);
            !beyond(class.mahalanobis2(lab), REACH * REACH)
                && own - surround.log_density(lab) >= LIKELIHOOD_RATIO.ln()
                && own - elsewhere.log_density(lab) >= ELSEWHERE_RATIO.ln()
        };
        let mut passed = 0;
        for lab in cloud_of([52.0, -3.0, 8.0], 6.0, 20_000, &mut rng) {
            assert_eq!(criterion.judge(lab).is_some(), exact(lab), "{lab:?}");
            passed += usize::from(exact(lab));
        }
        assert!(
            (1000..19_000).contains(&passed),
            "both decisions are met: {passed}"
        );
    }

    /// A textured class of two tones keeps both as centres; a colour far from both
    /// models is beyond the reach; without a surround the reach alone decides.
    #[test]
    fn models_keep_several_tones_and_the_reach_bounds_them() {
        let mut rng = SplitMix64::new(4);
        let tones = [
            cloud_of([40.0, 20.0, 30.0], 1.5, 300, &mut rng),
            cloud_of([70.0, 5.0, 50.0], 1.5, 300, &mut rng),
        ]
        .concat();
        let model = ColourModel::fit(&tones).unwrap();
        assert!(model.mahalanobis2([40.0, 20.0, 30.0]) < 1.0);
        assert!(model.mahalanobis2([70.0, 5.0, 50.0]) < 1.0);
        let alone = ClassColour::new(model, None, None);
        assert!(
            alone
                .judge([41.0, 19.0, 31.0])
                .is_some_and(|(_, c)| c > 0.5)
        );
        assert!(alone.judge([20.0, -30.0, -40.0]).is_none());
        assert!(ColourModel::fit(&[]).is_none());
    }
}
