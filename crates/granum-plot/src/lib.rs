//! granum-plot
