//! The names of the hand's 17 rigid bodies, its 16 articulations and its five digits.
//!
//! The numbering is the label numbering of the whole project (Intel's order): 0 forearm, 1 palm,
//! 2–4 thumb, 5–7 index, 8–10 middle, 11–13 ring, 14–16 pinky. Joint `j` connects bone
//! `Joint::parent()` to bone `Joint::child()`, and the child bone of joint `j` is bone `j + 1`.

use serde::{Deserialize, Serialize};

/// One of the hand model's 17 rigid bodies, numbered as the bone labels.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[repr(u8)]
pub enum Bone {
    /// The distal forearm and wrist (label 0).
    Forearm = 0,
    /// The palm: carpals and metacarpals of the four fingers (label 1).
    Palm,
    /// First metacarpal, from the CMC joint to the thumb MCP.
    ThumbMetacarpal,
    /// Thumb proximal phalanx, MCP to IP.
    ThumbProximal,
    /// Thumb distal phalanx, IP to the tip.
    ThumbDistal,
    /// Index proximal phalanx, MCP to PIP.
    IndexProximal,
    /// Index middle phalanx, PIP to DIP.
    IndexMiddle,
    /// Index distal phalanx, DIP to the tip.
    IndexDistal,
    /// Middle finger proximal phalanx.
    MiddleProximal,
    /// Middle finger middle phalanx.
    MiddleMiddle,
    /// Middle finger distal phalanx.
    MiddleDistal,
    /// Ring finger proximal phalanx.
    RingProximal,
    /// Ring finger middle phalanx.
    RingMiddle,
    /// Ring finger distal phalanx.
    RingDistal,
    /// Little finger proximal phalanx.
    PinkyProximal,
    /// Little finger middle phalanx.
    PinkyMiddle,
    /// Little finger distal phalanx.
    PinkyDistal,
}

impl Bone {
    /// Number of bones.
    pub const COUNT: usize = 17;

    /// All bones in label order.
    pub const ALL: [Bone; 17] = [
        Bone::Forearm,
        Bone::Palm,
        Bone::ThumbMetacarpal,
        Bone::ThumbProximal,
        Bone::ThumbDistal,
        Bone::IndexProximal,
        Bone::IndexMiddle,
        Bone::IndexDistal,
        Bone::MiddleProximal,
        Bone::MiddleMiddle,
        Bone::MiddleDistal,
        Bone::RingProximal,
        Bone::RingMiddle,
        Bone::RingDistal,
        Bone::PinkyProximal,
        Bone::PinkyMiddle,
        Bone::PinkyDistal,
    ];

    /// The bone's label (0..17).
    pub fn index(self) -> usize {
        self as usize
    }

    /// The bone with label `i`, if `i < 17`.
    pub fn from_index(i: usize) -> Option<Bone> {
        Bone::ALL.get(i).copied()
    }

    /// The bone this one hangs from in the kinematic tree; `None` for the forearm (the tree's
    /// root in the anatomical sense; the pose's root is the palm, see `HandPose`).
    pub fn parent(self) -> Option<Bone> {
        self.parent_joint().map(Joint::parent)
    }

    /// The joint that connects this bone to its parent; `None` for the forearm.
    pub fn parent_joint(self) -> Option<Joint> {
        match self {
            Bone::Forearm => None,
            b => Joint::from_index(b.index() - 1),
        }
    }

    /// The digit this bone belongs to; `None` for the forearm and the palm.
    pub fn finger(self) -> Option<Finger> {
        match self.index() {
            0 | 1 => None,
            i => Finger::from_index((i - 2) / 3),
        }
    }

    /// Position within its digit: 0 proximal (or metacarpal for the thumb), 1 middle, 2 distal.
    pub fn segment(self) -> Option<usize> {
        match self.index() {
            0 | 1 => None,
            i => Some((i - 2) % 3),
        }
    }

    /// The bone of `finger` at `segment` (0 = nearest the palm, 2 = the tip's bone).
    pub fn of_finger(finger: Finger, segment: usize) -> Option<Bone> {
        if segment < 3 {
            Bone::from_index(2 + finger.index() * 3 + segment)
        } else {
            None
        }
    }

    /// A short snake_case name, e.g. `index_middle`.
    pub fn name(self) -> &'static str {
        BONE_NAMES[self.index()]
    }
}

const BONE_NAMES: [&str; 17] = [
    "forearm",
    "palm",
    "thumb_metacarpal",
    "thumb_proximal",
    "thumb_distal",
    "index_proximal",
    "index_middle",
    "index_distal",
    "middle_proximal",
    "middle_middle",
    "middle_distal",
    "ring_proximal",
    "ring_middle",
    "ring_distal",
    "pinky_proximal",
    "pinky_middle",
    "pinky_distal",
];

impl std::fmt::Display for Bone {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// One of the five digits, thumb first (the label order).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[repr(u8)]
pub enum Finger {
    /// The thumb (pollex).
    Thumb = 0,
    /// The index finger.
    Index,
    /// The middle finger.
    Middle,
    /// The ring finger.
    Ring,
    /// The little finger.
    Pinky,
}

impl Finger {
    /// All digits, thumb first.
    pub const ALL: [Finger; 5] = [
        Finger::Thumb,
        Finger::Index,
        Finger::Middle,
        Finger::Ring,
        Finger::Pinky,
    ];

    /// 0 for the thumb .. 4 for the pinky.
    pub fn index(self) -> usize {
        self as usize
    }

    /// The digit with index `i`, if `i < 5`.
    pub fn from_index(i: usize) -> Option<Finger> {
        Finger::ALL.get(i).copied()
    }

    /// The digit's three bones, nearest the palm first.
    pub fn bones(self) -> [Bone; 3] {
        let b = 2 + 3 * self.index();
        [Bone::ALL[b], Bone::ALL[b + 1], Bone::ALL[b + 2]]
    }

    /// The digit's three joints, nearest the palm first (CMC, MCP, IP for the thumb; MCP, PIP,
    /// DIP for the fingers).
    pub fn joints(self) -> [Joint; 3] {
        let j = 1 + 3 * self.index();
        [Joint::ALL[j], Joint::ALL[j + 1], Joint::ALL[j + 2]]
    }

    /// The bone at the digit's tip.
    pub fn distal_bone(self) -> Bone {
        self.bones()[2]
    }

    /// Lower-case name.
    pub fn name(self) -> &'static str {
        ["thumb", "index", "middle", "ring", "pinky"][self.index()]
    }
}

impl std::fmt::Display for Finger {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// One of the hand model's 16 articulations. Joint `j` moves bone `j + 1` (its child) relative to
/// its parent bone.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[repr(u8)]
pub enum Joint {
    /// Forearm → palm.
    Wrist = 0,
    /// Palm → thumb metacarpal (carpometacarpal).
    ThumbCmc,
    /// Thumb metacarpal → thumb proximal phalanx.
    ThumbMcp,
    /// Thumb proximal → distal phalanx (interphalangeal).
    ThumbIp,
    /// Palm → index proximal phalanx.
    IndexMcp,
    /// Index proximal → middle phalanx.
    IndexPip,
    /// Index middle → distal phalanx.
    IndexDip,
    /// Palm → middle finger proximal phalanx.
    MiddleMcp,
    /// Middle finger PIP.
    MiddlePip,
    /// Middle finger DIP.
    MiddleDip,
    /// Palm → ring finger proximal phalanx.
    RingMcp,
    /// Ring finger PIP.
    RingPip,
    /// Ring finger DIP.
    RingDip,
    /// Palm → little finger proximal phalanx.
    PinkyMcp,
    /// Little finger PIP.
    PinkyPip,
    /// Little finger DIP.
    PinkyDip,
}

impl Joint {
    /// Number of joints.
    pub const COUNT: usize = 16;

    /// All joints, in order (joint `j` has child bone `j + 1`).
    pub const ALL: [Joint; 16] = [
        Joint::Wrist,
        Joint::ThumbCmc,
        Joint::ThumbMcp,
        Joint::ThumbIp,
        Joint::IndexMcp,
        Joint::IndexPip,
        Joint::IndexDip,
        Joint::MiddleMcp,
        Joint::MiddlePip,
        Joint::MiddleDip,
        Joint::RingMcp,
        Joint::RingPip,
        Joint::RingDip,
        Joint::PinkyMcp,
        Joint::PinkyPip,
        Joint::PinkyDip,
    ];

    /// The joint's index (0..16).
    pub fn index(self) -> usize {
        self as usize
    }

    /// The joint with index `i`, if `i < 16`.
    pub fn from_index(i: usize) -> Option<Joint> {
        Joint::ALL.get(i).copied()
    }

    /// The bone on the palm's (or forearm's) side of the joint.
    pub fn parent(self) -> Bone {
        match self.index() {
            0 => Bone::Forearm,
            i if (i - 1) % 3 == 0 => Bone::Palm,
            i => Bone::ALL[i],
        }
    }

    /// The bone the joint moves: bone `index() + 1`.
    pub fn child(self) -> Bone {
        Bone::ALL[self.index() + 1]
    }

    /// The digit the joint belongs to; `None` for the wrist.
    pub fn finger(self) -> Option<Finger> {
        self.child().finger()
    }

    /// A short snake_case name, e.g. `index_pip`.
    pub fn name(self) -> &'static str {
        JOINT_NAMES[self.index()]
    }
}

const JOINT_NAMES: [&str; 16] = [
    "wrist",
    "thumb_cmc",
    "thumb_mcp",
    "thumb_ip",
    "index_mcp",
    "index_pip",
    "index_dip",
    "middle_mcp",
    "middle_pip",
    "middle_dip",
    "ring_mcp",
    "ring_pip",
    "ring_dip",
    "pinky_mcp",
    "pinky_pip",
    "pinky_dip",
];

impl std::fmt::Display for Joint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn indices_round_trip_and_the_tree_matches_intel_order() {
        for (i, b) in Bone::ALL.iter().enumerate() {
            assert_eq!(b.index(), i);
            assert_eq!(Bone::from_index(i), Some(*b));
        }
        assert_eq!(Bone::from_index(17), None);
        for (i, j) in Joint::ALL.iter().enumerate() {
            assert_eq!(Joint::from_index(i), Some(*j));
            assert_eq!(j.child().index(), i + 1);
            assert_eq!(j.child().parent(), Some(j.parent()));
        }
        assert_eq!(Joint::from_index(16), None);
        // The parents of Intel's model_hand.json joints (rbi0), in order.
        let intel = [0, 1, 2, 3, 1, 5, 6, 1, 8, 9, 1, 11, 12, 1, 14, 15];
        let ours: Vec<usize> = Joint::ALL.iter().map(|j| j.parent().index()).collect();
        assert_eq!(ours, intel);
        assert_eq!(Bone::Forearm.parent(), None);
        assert_eq!(Bone::Palm.parent(), Some(Bone::Forearm));
        assert_eq!(Bone::RingMiddle.finger(), Some(Finger::Ring));
        assert_eq!(Bone::RingMiddle.segment(), Some(1));
        assert_eq!(Bone::of_finger(Finger::Pinky, 2), Some(Bone::PinkyDistal));
        assert_eq!(
            Finger::Index.joints(),
            [Joint::IndexMcp, Joint::IndexPip, Joint::IndexDip]
        );
    }
}
