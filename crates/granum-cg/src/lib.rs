//! granum-cg
