//! The musculoskeletal model: the database ([`database`]), segment poses (anatomical axes) and
//! joint centres ([`anatomical`]), which subject and database landmarks are compared
//! ([`landmarks`]), scaling to the child ([`scaling`]), muscle lines of action ([`paths`]), the
//! patellar cylinder wrap ([`wrap`]), the patellar mechanism ([`patella`]) and the rolling knee
//! ([`knee`]).

pub mod database;
pub mod anatomical;
pub mod knee;
pub mod landmarks;
pub mod patella;
pub mod paths;
pub mod scaling;
pub mod wrap;
