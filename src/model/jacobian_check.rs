//! The check the model's analytic Jacobians are held to: central differences of the rates.

use nalgebra::DMatrix;

/// Asserts that `analytic` (n x n) matches central differences of `rates(col, delta)`, the
/// rates with state `col` moved by `delta`, at steps of 1e-7 of each state's `scale`: each
/// entry within 1e-5 of the largest of its row (entries scaled by their column's state
/// scale, the size that matters in a Newton step). `case` names the point in a failure.
pub fn assert_matches_central_differences(
    analytic: &DMatrix<f64>,
    scale: &[f64],
    mut rates: impl FnMut(usize, f64) -> Vec<f64>,
    case: &str,
) {
    let n = analytic.ncols();
    for col in 0..n {
        let h = 1e-7 * scale[col];
        let (fp, fm) = (rates(col, h), rates(col, -h));
        for row in 0..n {
            let fd = (fp[row] - fm[row]) / (2.0 * h);
            let a = analytic[(row, col)];
            let row_size = (0..n).map(|c| analytic[(row, c)].abs() * scale[c]).fold(1e-300, f64::max);
            assert!(
                (a - fd).abs() * scale[col] <= 1e-5 * row_size,
                "{case}: d f{row} / d x{col}: analytic {a:e}, differences {fd:e}"
            );
        }
    }
}
