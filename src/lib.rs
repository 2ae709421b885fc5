//! Shared helpers of the validation suite in `tests/`: small scenes built in code.
