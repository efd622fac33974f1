//! Point loads on the deck as the recorders and the solves read them: the element a load
//! acts on with its condensed shape row (`ElementLoad`), and that row mapped onto the
//! vertical–torsional block's DOFs (`block_row`), shared by the time loop's contacts and the
//! quasi-static twin.

use crate::fem::model::element::Vec12;
use crate::fem::model::mesh::{BridgeModel, VT_LOCAL};

/// A downward point force acting on one element this step.
#[derive(Debug, Clone, Copy)]
pub struct ElementLoad {
    pub element: usize,
    /// Condensed local shape row at the load point (includes eccentricity).
    pub shape: Vec12,
    pub force_down_n: f64,
}

/// Loads on elements and contact rows for a set of deck positions with their downward forces.
pub fn element_load(
    model: &BridgeModel,
    x: f64,
    e_off: f64,
    force_down_n: f64,
) -> Option<ElementLoad> {
    let (e, xi) = model.locate(x)?;
    let shape = model.elements[e].shape(xi, e_off);
    Some(ElementLoad {
        element: e,
        shape,
        force_down_n,
    })
}

/// Map a condensed local shape row of element `e` onto VT block DOFs.
pub fn block_row(model: &BridgeModel, e: usize, shape: &Vec12) -> crate::fem::banded::SparseRow {
    let mut row = crate::fem::banded::SparseRow::default();
    fill_block_row(model, e, shape, &mut row);
    row
}

/// The entries of [`VT_LOCAL`] in the order of the element's local DOFs (uy, rx, rz of node
/// 1, then of node 2), the order a block row lists them in.
const VT_ROW_ORDER: [usize; 6] = [0, 2, 1, 3, 5, 4];

/// [`block_row`] into `row`'s own storage: the element's VT DOFs in local order, each with its
/// shape value, exact zeros left out.
pub fn fill_block_row(
    model: &BridgeModel,
    e: usize,
    shape: &Vec12,
    row: &mut crate::fem::banded::SparseRow,
) {
    let el = &model.elements[e];
    row.len = 0;
    for a in VT_ROW_ORDER {
        let i = el.vt_idx[a];
        if i != usize::MAX {
            row.push(i, shape[VT_LOCAL[a]]);
        }
    }
}
