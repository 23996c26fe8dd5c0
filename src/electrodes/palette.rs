//! The 8 base colours of the marker standard (data/spec/markers.md), in palette order.

/// A palette colour; the discriminant is its rank in palette order K < W < R < G < B < Y < C < M.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Colour {
    K = 0,
    W,
    R,
    G,
    B,
    Y,
    C,
    M,
}

pub const PALETTE: [Colour; 8] = [Colour::K, Colour::W, Colour::R, Colour::G, Colour::B, Colour::Y, Colour::C, Colour::M];

impl Colour {
    /// The printed sRGB value.
    pub fn rgb(self) -> [u8; 3] {
        match self {
            Colour::K => [20, 20, 20],
            Colour::W => [245, 245, 245],
            Colour::R => [200, 30, 45],
            Colour::G => [20, 150, 60],
            Colour::B => [30, 60, 200],
            Colour::Y => [245, 215, 30],
            Colour::C => [0, 175, 210],
            Colour::M => [190, 40, 170],
        }
    }

    pub fn letter(self) -> char {
        b"KWRGBYCM"[self as usize] as char
    }

    pub fn from_letter(c: char) -> Option<Colour> {
        PALETTE.iter().copied().find(|p| p.letter() == c)
    }
}
