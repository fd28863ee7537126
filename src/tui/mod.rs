//! The terminal explorer: app state + update (plain Rust), views, event loop.
