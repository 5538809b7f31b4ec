//! On-board release-timing optimisation (issue 5). Being written.
