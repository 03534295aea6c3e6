//! granum-study
