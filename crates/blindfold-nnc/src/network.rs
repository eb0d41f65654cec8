//! The only module that talks to the `fuzzy-artmap` crate: ARTa on the 6-D F/T pattern, ARTb on
//! the 6-D motion code ([`crate::encoding`]), map field between them.

use crate::config::NetworkConfig;
use crate::encoding;
use blindfold_core::PrimitiveMotion;
use fuzzy_artmap::{
    ArtmapError, FuzzyArtParams, FuzzyArtmap, FuzzyArtmapParams, MatchTracking, OverflowPolicy, SearchRule,
};
use serde::{Deserialize, Serialize};

thread_local! {
    /// The choice values of one [`MotionNet::rank`] call, kept between calls so a decision does not
    /// allocate (one per thread: a network is shared read-only between the threads of a study).
    static T_ALL: std::cell::RefCell<Vec<f64>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// Input dimension of ARTa (the F/T pattern) and of ARTb (the motion code).
pub const DIM: usize = 6;

/// The network's answer for one pattern.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Recall {
    /// The predicted primitive motion.
    pub motion: PrimitiveMotion,
    /// The ARTa category that won.
    pub category: usize,
}

/// What training one pair did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Trained {
    /// ARTa category that coded the pattern, `None` on match-tracking overflow (nothing learned).
    pub category: Option<usize>,
    /// Whether a new ARTa category was committed.
    pub new_category: bool,
}

/// No motion: an ARTa category without a map-field link (in [`MotionNet`]'s per-category cache).
const UNMAPPED: u8 = u8::MAX;

/// Fuzzy ARTMAP from F/T patterns to primitive motions.
///
/// Beside the network it keeps the motion each ARTa category predicts (its map-field link
/// decoded through ARTb), one byte per category, so that [`MotionNet::rank`] reads one byte per
/// category instead of a link and an ARTb prototype. It is derived data: rebuilt whenever a
/// network is read, brought up to date by [`MotionNet::train`], never stored.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(try_from = "FuzzyArtmap", into = "FuzzyArtmap")]
pub struct MotionNet {
    net: FuzzyArtmap,
    /// The motion index of ARTb category `k` ([`UNMAPPED`] if its prototype decodes to none).
    motion_of_b: Vec<u8>,
    /// The motion index ARTa category `j` predicts ([`UNMAPPED`] without a link).
    motion_of_a: Vec<u8>,
}

impl From<MotionNet> for FuzzyArtmap {
    fn from(m: MotionNet) -> Self {
        m.net
    }
}

impl TryFrom<FuzzyArtmap> for MotionNet {
    type Error = ArtmapError;
    /// A network read from a file (an EKB) must have the structure [`MotionNet::new`] builds: 6-D patterns
    /// in, 6-D motion codes out. Anything else would be used as if it had, and a crafted file with a valid
    /// checksum could stop the controller on every pattern.
    fn try_from(net: FuzzyArtmap) -> Result<Self, ArtmapError> {
        let bad = |reason: String| ArtmapError::InconsistentModel { reason };
        let (a, b) = (net.art_a().dim(), net.art_b().dim());
        if (a, b) != (DIM, DIM) {
            return Err(bad(format!(
                "the motion network maps {a}-D patterns to {b}-D codes, expected {DIM} and {DIM}"
            )));
        }
        Ok(MotionNet::with_cache(net))
    }
}

impl MotionNet {
    /// An untrained network with the paper's structure and `cfg`'s parameters (MT+, the paper's
    /// search rule, overflow skips the input).
    pub fn new(cfg: &NetworkConfig) -> Result<Self, ArtmapError> {
        let params = FuzzyArtmapParams {
            art_a: FuzzyArtParams { alpha: cfg.alpha, beta: cfg.beta, rho: cfg.rho_a_bar, search: SearchRule::Paper },
            art_b: FuzzyArtParams { alpha: cfg.alpha, beta: cfg.beta, rho: cfg.rho_b, search: SearchRule::Paper },
            rho_ab: cfg.rho_map,
            match_tracking: MatchTracking::Plus { epsilon: cfg.match_tracking_epsilon },
            overflow: OverflowPolicy::Skip,
        }
        .check()?;
        Ok(MotionNet::with_cache(FuzzyArtmap::new(params, DIM, DIM)?))
    }

    fn with_cache(net: FuzzyArtmap) -> Self {
        let mut m = MotionNet { net, motion_of_b: Vec::new(), motion_of_a: Vec::new() };
        m.rebuild_cache();
        m
    }

    fn rebuild_cache(&mut self) {
        self.motion_of_b = (0..self.net.art_b().len()).map(|k| self.decode_b(k)).collect();
        self.motion_of_a = (0..self.net.art_a().len()).map(|j| self.link_motion(j)).collect();
    }

    /// The motion index ARTb category `k`'s prototype decodes to.
    fn decode_b(&self, k: usize) -> u8 {
        encoding::decode(self.net.art_b().lower_corner(k)).index() as u8
    }

    fn link_motion(&self, j: usize) -> u8 {
        self.net.map_field(j).and_then(|k| self.motion_of_b.get(k).copied()).unwrap_or(UNMAPPED)
    }

    /// The parameters the network was built with (read back from the network itself, so an EKB
    /// written before it recorded them still says what it was trained with).
    pub fn parameters(&self) -> NetworkConfig {
        let p: FuzzyArtmapParams = self.net.params().into();
        let match_tracking_epsilon = p.match_tracking.epsilon();
        NetworkConfig {
            rho_a_bar: p.art_a.rho,
            rho_map: p.rho_ab,
            rho_b: p.art_b.rho,
            beta: p.art_a.beta,
            alpha: p.art_a.alpha,
            match_tracking_epsilon,
            // The network holds no record of what its input was encoded from:
            // [`crate::Knowledge::input`] does.
            input: crate::config::InputEncoding::Scaled,
        }
    }

    /// Trains one (pattern, motion) pair on-line.
    pub fn train(&mut self, pattern: &[f64; DIM], motion: PrimitiveMotion) -> Result<Trained, ArtmapError> {
        let out = self.net.train_one(pattern, &encoding::encode(motion))?;
        // The cache: a new or widened ARTb category can change what a prototype decodes to (then every
        // link through it), otherwise only the trained ARTa category's link changed.
        if let Some(k) = out.art_b_category()
            && (self.motion_of_b.get(k) != Some(&self.decode_b(k)) || self.motion_of_b.len() != self.net.art_b().len())
        {
            self.rebuild_cache();
        }
        if let Some(j) = out.art_a_category() {
            let m = self.link_motion(j);
            match self.motion_of_a.get_mut(j) {
                Some(slot) => *slot = m,
                None => self.motion_of_a.push(m),
            }
        }
        debug_assert_eq!(self.motion_of_a.len(), self.net.art_a().len());
        Ok(Trained { category: out.art_a_category(), new_category: out.art_a_new() })
    }

    /// Predicts the motion for `pattern`.
    pub fn predict(&self, pattern: &[f64; DIM]) -> Result<Recall, ArtmapError> {
        // Allocation-free: the ARTb prototype (lower corner of its box) is the motion code, since
        // each ARTb category holds one code at rho_b = 0.9 (see `encoding`).
        let p = self.net.predict_category(pattern)?;
        let motion = encoding::decode(self.net.art_b().lower_corner(p.art_b_category));
        Ok(Recall { motion, category: p.art_a_category })
    }

    /// The network's ranking of the twelve motions for `pattern`: for each motion (in
    /// [`PrimitiveMotion::ALL`] order) the best choice value `T_j = |I ∧ w_j| / (alpha + |w_j|)`
    /// (eq. 2 of Carpenter et al.; the function Fuzzy ARTMAP's prediction maximises) over the ARTa
    /// categories the map field sends to that motion and `usable` accepts, with that category;
    /// `None` for a motion no usable category predicts. The first choice of [`MotionNet::predict`]
    /// is the motion with the largest value when every category is usable (to rounding: the values come from
    /// [`fuzzy_artmap::FuzzyArt::choices_into`]). An invalid pattern ranks nothing (all `None`).
    /// `usable(j, m)` is asked with category `j`'s motion `m`.
    pub fn rank(
        &self,
        pattern: &[f64; DIM],
        usable: impl Fn(usize, PrimitiveMotion) -> bool,
    ) -> [Option<(f64, usize)>; 12] {
        let art_a = self.net.art_a();
        T_ALL.with_borrow_mut(|t_all| {
            let mut best: [Option<(f64, usize)>; 12] = [None; 12];
            if art_a.choices_into(pattern, t_all).is_err() {
                return best;
            }
            // The running best per motion as plain arrays (-inf: none yet), so the common case, a
            // category that does not beat its motion's best, is one load and one compare.
            let mut best_t = [f64::NEG_INFINITY; 12];
            let mut best_j = [usize::MAX; 12];
            for (j, (&t, &m)) in t_all.iter().zip(&self.motion_of_a).enumerate() {
                let m = usize::from(m);
                // Ties go to the lowest category index, as in prediction. `usable` is asked only of
                // a category that would improve its motion's best (a few per motion, not every one).
                if m < 12 && t > best_t[m] && usable(j, PrimitiveMotion::ALL[m]) {
                    best_t[m] = t;
                    best_j[m] = j;
                }
            }
            for ((b, &t), &j) in best.iter_mut().zip(&best_t).zip(&best_j) {
                if j != usize::MAX {
                    *b = Some((t, j));
                }
            }
            best
        })
    }

    /// The motion ARTa category `category` predicts through the map field, `None` if it has no
    /// link (or there is no such category).
    pub fn motion_of(&self, category: usize) -> Option<PrimitiveMotion> {
        let k = self.net.map_field(category)?;
        Some(encoding::decode(self.net.art_b().lower_corner(k)))
    }

    /// Number of committed ARTa categories.
    pub fn categories(&self) -> usize {
        self.net.art_a().len()
    }

    /// The underlying network.
    pub fn artmap(&self) -> &FuzzyArtmap {
        &self.net
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::campaign::SplitMix64;
    use crate::config::NncConfig;

    /// The ranking is the argmax over the usable categories of each motion, ties to the lower index: checked
    /// against that definition, asked of every category, for predicates that reject none, some, most and all.
    #[test]
    fn the_ranking_is_the_best_usable_category_of_each_motion() {
        let cfg = NncConfig::from_toml_str("[network]\nrho_a_bar = 0.95\n").unwrap();
        let mut net = MotionNet::new(cfg.network()).unwrap();
        let mut rng = SplitMix64::new(11);
        for _ in 0..600 {
            // Coarse values: many categories share a choice value, so the ties are exercised.
            let p: [f64; DIM] = std::array::from_fn(|_| 0.25 + 0.125 * (rng.next_u64() % 5) as f64);
            net.train(&p, PrimitiveMotion::ALL[(rng.next_u64() % 12) as usize]).unwrap();
        }
        assert!(net.categories() > 100, "{} categories", net.categories());
        let hash = |j: usize| (j as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 56;
        for keep in [256u64, 200, 64, 8, 0] {
            let usable = |j: usize, _: PrimitiveMotion| hash(j) < keep;
            for _ in 0..50 {
                let p: [f64; DIM] = std::array::from_fn(|_| 0.25 + 0.125 * (rng.next_u64() % 5) as f64);
                let got = net.rank(&p, usable);
                let mut t_all = Vec::new();
                net.artmap().art_a().choices_into(&p, &mut t_all).unwrap();
                let mut want: [Option<(f64, usize)>; 12] = [None; 12];
                for (j, &t) in t_all.iter().enumerate() {
                    let Some(m) = net.motion_of(j) else { continue };
                    let b = &mut want[m.index()];
                    if usable(j, m) && b.is_none_or(|(bt, _)| t > bt) {
                        *b = Some((t, j));
                    }
                }
                assert_eq!(got, want, "keep {keep}");
            }
        }
    }

    /// The per-category motion cache says what the map field and ARTb say, after any training, after a
    /// read, and whatever the map-field vigilance (at 0 a mismatch clears a link).
    #[test]
    fn the_motion_cache_follows_the_network() {
        for rho_map in ["0.0", "0.7"] {
            let cfg = NncConfig::from_toml_str(&format!("[network]\nrho_map = {rho_map}\nrho_a_bar = 0.9\n")).unwrap();
            let mut net = MotionNet::new(cfg.network()).unwrap();
            let mut rng = SplitMix64::new(7);
            let check = |net: &MotionNet| {
                assert_eq!(net.motion_of_a.len(), net.categories());
                for j in 0..net.categories() {
                    let cached = net.motion_of_a[j];
                    let want = net.motion_of(j).map_or(UNMAPPED, |m| m.index() as u8);
                    assert_eq!(cached, want, "category {j} (rho_map {rho_map})");
                }
            };
            let mut unmapped = 0;
            for _ in 0..400 {
                let p: [f64; DIM] = std::array::from_fn(|_| 0.3 + 0.4 * rng.next_f64());
                let m = PrimitiveMotion::ALL[(rng.next_u64() % 12) as usize];
                net.train(&p, m).unwrap();
                check(&net);
            }
            unmapped += net.motion_of_a.iter().filter(|&&m| m == UNMAPPED).count();
            assert_eq!(rho_map == "0.0", unmapped > 0, "rho_map {rho_map}: {unmapped} links cleared");
            let read: MotionNet = serde_json::from_str(&serde_json::to_string(&net).unwrap()).unwrap();
            check(&read);
            assert_eq!(read.motion_of_a, net.motion_of_a);
        }
    }
}
