//! The local interpolation functions A(t), A(0) = I, A(1) = A, written once for the plane and
//! space over the local map A_k = R_k S_k.
//!
//! A new interpolation is one variant of [`Interp`] here, its name, and its two local
//! functions below — A(t) and the stretch S(A(t)) the `symmetric` error compares — with an arm
//! in each match; nothing else changes.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use super::{InterpolateDim, Local};

/// The local interpolation function A(t), A(0) = I, A(1) = A.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum Interp {
    /// (1 − t) I + t A.
    Linear,
    /// R(tθ) ((1 − t) I + t S) (Alexa et al. 2000).
    #[default]
    Polar,
    /// R(tθ) S^t (Kaji et al. 2012).
    Exp,
}

names!(Interp { Linear => "linear", Polar => "polar", Exp => "exp" });

impl Interp {
    /// A_k(t) of one element.
    pub(super) fn at<D: InterpolateDim>(self, local: &Local<D>, t: f64) -> D::Map {
        match self {
            Interp::Linear => linear(local, t),
            Interp::Polar => polar(local, t),
            Interp::Exp => exp(local, t),
        }
    }

    /// S_k(t), the symmetric part of A_k(t) (for the `symmetric` error).
    pub(super) fn stretch_at<D: InterpolateDim>(self, local: &Local<D>, t: f64) -> D::Map {
        match self {
            Interp::Linear => D::stretch(linear(local, t)),
            Interp::Polar => polar_stretch(local, t),
            Interp::Exp => exp_stretch(local, t),
        }
    }
}

/// (1 − t) I + t A.
fn linear<D: InterpolateDim>(l: &Local<D>, t: f64) -> D::Map {
    D::IDENTITY * (1.0 - t) + l.a * t
}

/// R(t) ((1 − t) I + t S).
fn polar<D: InterpolateDim>(l: &Local<D>, t: f64) -> D::Map {
    D::rotation_at(l.rotation, t) * polar_stretch(l, t)
}

/// (1 − t) I + t S.
fn polar_stretch<D: InterpolateDim>(l: &Local<D>, t: f64) -> D::Map {
    D::IDENTITY * (1.0 - t) + l.s * t
}

/// R(t) S^t.
fn exp<D: InterpolateDim>(l: &Local<D>, t: f64) -> D::Map {
    D::rotation_at(l.rotation, t) * exp_stretch(l, t)
}

/// S^t.
fn exp_stretch<D: InterpolateDim>(l: &Local<D>, t: f64) -> D::Map {
    D::stretch_power(&l.s_eigen, t)
}
