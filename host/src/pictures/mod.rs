//! The pictures of a plan: what they show ([`scene`]), the SVG ([`svg`]), the PNG rendered from
//! it ([`png`]), and the bundled font both are set in ([`fonts`]).

pub mod fonts;
pub mod png;
pub mod scene;
pub mod svg;
