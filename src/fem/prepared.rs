//! The prepared bridge: everything about a bridge that every crossing of it reuses (the mesh,
//! the factored stiffness, the lowest modes, Rayleigh damping, the self-weight state), and the
//! automatic time step read from it. A room of its own, below the driver (`analysis`), the
//! quasi-static twin (`statics`), the water's coupling (`water`) and the outcome shaping
//! (`outcome`), which all read it: none of them imports the driver.

use super::SolveError;
use super::banded::{BandedCholesky, DenseInverse};
use super::modal::{self, Mode};
use super::model::mesh::BridgeModel;
use super::model::vehicle::Column;
use super::model::{Analysis, Bridge, Scenario};
use super::result::{Damping, ModeInfo};

/// Everything about a bridge that every crossing of it can reuse.
#[derive(Debug, Clone)]
pub struct PreparedBridge {
    pub model: BridgeModel,
    /// Cholesky factor of the VT block's stiffness (static solves).
    pub k_factor: BandedCholesky,
    /// K⁻¹ of the VT block when small enough: a static placement is then a few axpys.
    pub k_inv: Option<DenseInverse>,
    /// Cholesky factor of the lateral block's stiffness (current and boats).
    pub lat_factor: BandedCholesky,
    pub vt_modes: Vec<(Mode, &'static str)>,
    pub frequencies: Vec<ModeInfo>,
    pub damping: Damping,
    /// VT displacements under self-weight.
    pub self_weight: Vec<f64>,
    pub self_weight_draft_m: f64,
    pub warnings: Vec<String>,
}

/// Bridges prepared for the scenarios a solver meets, by bridge and analysis: a plan's cases
/// share one, the points of a robust search's box (other masses, water, damping) each have
/// their own. Holds the [`Self::CAPACITY`] most recently used; shared by a worker's threads.
#[derive(Default)]
pub struct PreparedBridges(std::sync::Mutex<Vec<(String, std::sync::Arc<PreparedBridge>)>>);

impl PreparedBridges {
    pub const CAPACITY: usize = 8;

    /// The prepared bridge of `s` (prepared now if it is not held).
    pub fn get(&self, s: &Scenario) -> Result<std::sync::Arc<PreparedBridge>, SolveError> {
        let key = serde_json::to_string(&(&s.bridge, &s.analysis)).expect("bridge serialises");
        {
            let mut held = self.0.lock().expect("prepared bridges");
            if let Some(i) = held.iter().position(|(k, _)| *k == key) {
                let e = held.remove(i);
                let p = e.1.clone();
                held.push(e);
                return Ok(p);
            }
        }
        // Prepared outside the lock: another thread may prepare another bridge meanwhile.
        let p = std::sync::Arc::new(prepare(&s.bridge, &s.analysis)?);
        let mut held = self.0.lock().expect("prepared bridges");
        if held.len() >= Self::CAPACITY {
            held.remove(0);
        }
        held.push((key, p.clone()));
        Ok(p)
    }
}

impl PreparedBridge {
    /// The first vertical bending mode's frequency [Hz] (the lowest mode if none is labelled
    /// vertical): what a crossing's peak speed scales with.
    pub fn first_vertical_hz(&self) -> f64 {
        self.vt_modes
            .iter()
            .find(|m| m.1 == "vertical")
            .or(self.vt_modes.first())
            .map_or(0.0, |m| hz(m.0.omega))
    }
}

pub(crate) fn numerical(e: impl std::fmt::Display) -> SolveError {
    SolveError::Numerical(e.to_string())
}

/// Mesh the bridge, solve its self-weight, find its lowest modes and Rayleigh coefficients.
pub fn prepare(bridge: &Bridge, analysis: &Analysis) -> Result<PreparedBridge, SolveError> {
    let elements = (bridge.length_m / analysis.element_length_m).round();
    if !(elements.is_finite() && elements <= crate::limits::MAX_ELEMENTS as f64) {
        return Err(SolveError::Limit(format!(
            "{elements} elements; at most {}",
            crate::limits::MAX_ELEMENTS
        )));
    }
    let model = BridgeModel::build(bridge, analysis);
    let k_factor = BandedCholesky::factor(&model.vt.k).map_err(numerical)?;
    let mut self_weight = model.self_weight_load();
    k_factor.solve_in_place(&mut self_weight);
    let self_weight_draft_m = (0..model.nodes_x.len())
        .map(|i| -model.node_value(&self_weight, i, super::model::element::dof::UY))
        .fold(0.0, f64::max);

    let mut warnings = Vec::new();
    let label = |m: &Mode| -> &'static str {
        let mut mphi = vec![0.0; m.shape.len()];
        model.vt.m.mul_into(&m.shape, &mut mphi);
        let (mut roll, mut all) = (0.0, 0.0);
        for (i, d) in model.vt.dofs.iter().enumerate() {
            let e = m.shape[i] * mphi[i];
            all += e;
            if d.local == super::model::element::dof::RX {
                roll += e;
            }
        }
        if roll > 0.5 * all {
            "torsional"
        } else {
            "vertical"
        }
    };
    let mut vt_modes = Vec::new();
    for q in [8, 16, 32] {
        let modes = modal::lowest_modes(&k_factor, &model.vt.m, q).map_err(numerical)?;
        vt_modes = modes
            .into_iter()
            .map(|m| {
                let l = label(&m);
                (m, l)
            })
            .collect::<Vec<_>>();
        if vt_modes.iter().filter(|m| m.1 == "vertical").count() >= 2 || q >= model.vt.n() {
            break;
        }
    }
    let lat_factor = BandedCholesky::factor(&model.lateral.k).map_err(numerical)?;
    let lateral = modal::lowest_modes(&lat_factor, &model.lateral.m, 3).map_err(numerical)?;
    let mut frequencies: Vec<ModeInfo> = vt_modes
        .iter()
        .map(|(m, l)| ModeInfo {
            frequency_hz: hz(m.omega),
            kind: l.to_string(),
        })
        .chain(lateral.iter().map(|m| ModeInfo {
            frequency_hz: hz(m.omega),
            kind: "lateral".into(),
        }))
        .collect();
    frequencies.sort_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz));

    let vertical: Vec<f64> = vt_modes
        .iter()
        .filter(|m| m.1 == "vertical")
        .map(|m| m.0.omega)
        .collect();
    let xi = analysis.damping_ratio;
    let (w1, w2) = match vertical.as_slice() {
        [a, b, ..] => (*a, *b),
        [a] => {
            warnings
                .push("only one vertical mode found: Rayleigh damping fitted to it alone".into());
            (*a, *a)
        }
        [] => return Err(SolveError::Numerical("no vertical mode found".into())),
    };
    let (alpha_m, beta_k) = if xi > 0.0 {
        modal::rayleigh(xi, w1, w2)
    } else {
        (0.0, 0.0)
    };
    let k_inv = DenseInverse::new(&k_factor);
    Ok(PreparedBridge {
        model,
        k_factor,
        k_inv,
        lat_factor,
        vt_modes,
        frequencies,
        damping: Damping {
            damping_ratio: xi,
            alpha_m,
            beta_k,
            anchor_frequencies_hz: vec![hz(w1), hz(w2)],
        },
        self_weight,
        self_weight_draft_m,
        warnings,
    })
}

fn hz(omega: f64) -> f64 {
    omega / (2.0 * std::f64::consts::PI)
}

/// The time step used when the scenario gives none: 40 steps per period of the fastest motion
/// that matters (the vehicles' body modes, the first six vertical and first two torsional
/// bridge modes), at most
/// 0.01 s, and short enough that an axle never jumps an element.
pub fn default_time_step(p: &PreparedBridge, column: &Column, speed_ms: f64) -> f64 {
    let first = |kind: &str, n: usize| {
        p.vt_modes
            .iter()
            .filter(|m| m.1 == kind)
            .take(n)
            .map(|m| hz(m.0.omega))
            .fold(0.0, f64::max)
    };
    // Roll drives the deck-edge deflection under eccentric loads: its first modes count too.
    let f_bridge = first("vertical", 6).max(first("torsional", 2));
    let f = column.max_body_frequency_hz().max(f_bridge).max(1e-3);
    let mut h = (1.0 / (40.0 * f)).min(0.01);
    if speed_ms > 0.0 {
        h = h.min(p.model.element_length / speed_ms);
    }
    h
}
