//! Figures as SVG (text is drawn by the viewer, so no system font is needed on the machine that
//! makes them).
