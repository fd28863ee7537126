//! Monte Carlo validation of a design (issue 5).
