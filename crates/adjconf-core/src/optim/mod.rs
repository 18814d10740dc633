//! Nonlinear programming by SQP with Clarabel QP subproblems (SPEC §3).
