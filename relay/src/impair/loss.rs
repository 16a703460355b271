//! Loss models: Bernoulli and Gilbert–Elliott (two-state Markov, bursty).

use super::config::LossConfig;
use super::rng::{chance, StreamRng};

/// Compiled loss model (validated parameters) plus its Markov state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum LossModel {
    /// Nothing is lost.
    #[default]
    None,
    /// Independent loss with probability `p`.
    Bernoulli {
        /// Loss probability.
        p: f64,
    },
    /// Gilbert–Elliott: the state decides the loss probability, then moves.
    GilbertElliott {
        /// Probability good → bad per sample.
        p_gb: f64,
        /// Probability bad → good per sample.
        p_bg: f64,
        /// Loss probability in the good state.
        loss_good: f64,
        /// Loss probability in the bad state.
        loss_bad: f64,
        /// Current state.
        bad: bool,
    },
}

impl LossModel {
    /// Compiles a configuration, keeping the Markov state of `previous` if it is also
    /// Gilbert–Elliott (so a runtime change does not reset a burst).
    pub fn from_config(cfg: Option<&LossConfig>, previous: &LossModel) -> Self {
        match cfg {
            None => LossModel::None,
            Some(LossConfig::Bernoulli { p }) => LossModel::Bernoulli { p: *p },
            Some(LossConfig::GilbertElliott {
                p_good_to_bad,
                p_bad_to_good,
                loss_in_good,
                loss_in_bad,
            }) => LossModel::GilbertElliott {
                p_gb: *p_good_to_bad,
                p_bg: *p_bad_to_good,
                loss_good: *loss_in_good,
                loss_bad: *loss_in_bad,
                bad: matches!(previous, LossModel::GilbertElliott { bad: true, .. }),
            },
        }
    }

    /// Decides whether the current sample is lost and advances the state.
    #[inline]
    pub fn is_lost(&mut self, rng: &mut StreamRng) -> bool {
        match self {
            LossModel::None => false,
            LossModel::Bernoulli { p } => *p > 0.0 && chance(rng, *p),
            LossModel::GilbertElliott {
                p_gb,
                p_bg,
                loss_good,
                loss_bad,
                bad,
            } => {
                let p = if *bad { *loss_bad } else { *loss_good };
                let lost = chance(rng, p);
                let flip = if *bad { *p_bg } else { *p_gb };
                if chance(rng, flip) {
                    *bad = !*bad;
                }
                lost
            }
        }
    }

    /// Long-run loss rate of the model.
    pub fn stationary_loss(&self) -> f64 {
        match *self {
            LossModel::None => 0.0,
            LossModel::Bernoulli { p } => p,
            LossModel::GilbertElliott {
                p_gb,
                p_bg,
                loss_good,
                loss_bad,
                bad,
            } => {
                let s = p_gb + p_bg;
                if s <= 0.0 {
                    // Never leaves its state.
                    if bad {
                        loss_bad
                    } else {
                        loss_good
                    }
                } else {
                    (p_bg * loss_good + p_gb * loss_bad) / s
                }
            }
        }
    }
}
