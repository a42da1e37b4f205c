//! Evaluation: contact loss (eq. 10), tracking errors (eq. 11), Welch's t-test, tables and figures.
