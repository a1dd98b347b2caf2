//! Pictures of grid worlds: PNG frames, animated GIFs, terminal drawings.
