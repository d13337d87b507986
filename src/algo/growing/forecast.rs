//! How far growth has come, estimated from its waves: growth has no known total (it stops
//! when a wave adds nothing), but its waves shrink roughly geometrically once the classes
//! have met their borders, so the points still to come can be forecast from the recent
//! waves' rate of decay. The estimate is what a progress bar shows; it is `None` while
//! the waves are not shrinking (a class still spreading), when no forecast can be made.

/// Waves the decay rate is fitted over: enough to smooth a wave that meets a small gap,
/// few enough to follow a change of regime.
const WINDOW: usize = 10;

/// Waves needed before a first estimate.
const FIRST_ESTIMATE: usize = 3;

/// Decay ratios above this are taken as "not shrinking": the forecast `q / (1 − q)` of
/// the waves still to come grows without bound as `q` nears 1.
const MAX_DECAY: f64 = 0.97;

/// Ceiling of the estimate before growth has ended: the forecast is never certain.
const CEILING: f32 = 0.99;

/// A running estimate of growth's progress, fed one wave at a time.
#[derive(Clone, Debug, Default)]
pub struct GrowthForecast {
    /// Points added in the last [`WINDOW`] waves, oldest first.
    recent: std::collections::VecDeque<usize>,
    /// Points added so far.
    grown: usize,
    /// Waves seen.
    waves: usize,
    /// Growth stops after this many waves at the latest (`None`: no useful bound).
    wave_limit: Option<usize>,
    /// The highest estimate given, so the bar never goes back.
    shown: f32,
}

impl GrowthForecast {
    /// A forecast for growth that stops after `wave_limit` waves at the latest; a limit
    /// far beyond any real growth (the default one million) gives no information and is
    /// better passed as `None`.
    pub fn new(wave_limit: Option<usize>) -> Self {
        Self {
            wave_limit,
            ..Self::default()
        }
    }

    /// Records a wave that added `added` points; returns the estimated fraction of the
    /// growth done (0..1, never lower than an earlier estimate), or `None` when there is
    /// no estimate yet.
    pub fn observe(&mut self, added: usize) -> Option<f32> {
        self.waves += 1;
        self.grown += added;
        if self.recent.len() == WINDOW {
            self.recent.pop_front();
        }
        self.recent.push_back(added);
        let by_decay = self.by_decay();
        let by_limit = self
            .wave_limit
            .map(|limit| self.waves as f32 / limit.max(1) as f32);
        let estimate = match (by_decay, by_limit) {
            (Some(a), Some(b)) => a.max(b),
            (a, b) => a.or(b)?,
        };
        self.shown = self.shown.max(estimate.min(CEILING));
        Some(self.shown)
    }

    /// `grown / (grown + still to come)`, the points still to come forecast from the
    /// least-squares decay rate of the recent waves' sizes (a line through their
    /// logarithms).
    fn by_decay(&self) -> Option<f32> {
        if self.recent.len() < FIRST_ESTIMATE {
            return None;
        }
        let n = self.recent.len() as f64;
        let logs: Vec<f64> = self
            .recent
            .iter()
            .map(|&a| (a.max(1) as f64).ln())
            .collect();
        let mean_x = (n - 1.0) / 2.0;
        let mean_y = logs.iter().sum::<f64>() / n;
        let (mut sxy, mut sxx) = (0.0, 0.0);
        for (x, y) in logs.iter().enumerate() {
            let dx = x as f64 - mean_x;
            sxy += dx * (y - mean_y);
            sxx += dx * dx;
        }
        let slope = sxy / sxx;
        let decay = slope.exp();
        if decay > MAX_DECAY {
            return None;
        }
        // The fitted size of the last wave, then the geometric series after it.
        let last = (mean_y + slope * (n - 1.0 - mean_x)).exp();
        let to_come = last * decay / (1.0 - decay);
        let grown = self.grown as f64;
        Some((grown / (grown + to_come)) as f32)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Feeds `waves` and returns every estimate.
    fn estimates(forecast: &mut GrowthForecast, waves: &[usize]) -> Vec<Option<f32>> {
        waves.iter().map(|&a| forecast.observe(a)).collect()
    }

    #[test]
    fn geometric_waves_are_forecast_close_to_their_true_progress() {
        // Waves of 5000 · 0.9^k: the true fraction after each wave is known in closed form
        // (the series' total is 50,000).
        let waves: Vec<usize> = (0..80)
            .map(|k| (5000.0 * 0.9f64.powi(k)).round() as usize)
            .collect();
        let total: usize = waves.iter().sum();
        let mut forecast = GrowthForecast::new(None);
        let mut done = 0;
        for (k, &a) in waves.iter().enumerate() {
            done += a;
            let estimate = forecast.observe(a);
            if k + 1 < FIRST_ESTIMATE {
                assert_eq!(estimate, None, "wave {k}: no estimate from too few waves");
                continue;
            }
            let estimate = estimate.expect("shrinking waves give an estimate");
            let truth = done as f32 / total as f32;
            // Rounding the small waves bends the logarithms slightly: 0.03 covers it.
            assert!(
                (estimate - truth.min(CEILING)).abs() < 0.03,
                "wave {k}: estimated {estimate}, true {truth}"
            );
        }
    }

    #[test]
    fn spreading_waves_give_no_estimate_and_shrinking_ones_never_go_back() {
        let mut forecast = GrowthForecast::new(None);
        // A class spreading over a plane: each ring wider than the last.
        let spreading: Vec<usize> = (1..=20).map(|k| 100 * k).collect();
        assert!(
            estimates(&mut forecast, &spreading)
                .iter()
                .all(Option::is_none)
        );
        // Then it meets its borders and the waves shrink, noisily.
        let shrinking = [
            1500, 900, 1100, 600, 700, 300, 400, 150, 200, 60, 90, 20, 30, 5,
        ];
        let given: Vec<f32> = estimates(&mut forecast, &shrinking)
            .into_iter()
            .flatten()
            .collect();
        assert!(!given.is_empty(), "shrinking waves give estimates");
        assert!(
            given.windows(2).all(|w| w[1] >= w[0]),
            "{given:?} goes back"
        );
        assert!(given.iter().all(|&f| (0.0..=CEILING).contains(&f)));
    }

    #[test]
    fn a_wave_limit_bounds_the_progress_from_below() {
        // Growth without colours runs at most a few waves, whatever their sizes.
        let mut forecast = GrowthForecast::new(Some(4));
        let given = estimates(&mut forecast, &[100, 200, 400]);
        assert_eq!(given, vec![Some(0.25), Some(0.5), Some(0.75)]);
    }
}
