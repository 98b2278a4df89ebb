//! Friction as a property of a pair of surfaces (docs/world.md): the robot's
//! surfaces (the gripping faces' pads, the fingertips, the rest of the hand
//! and the arm, the table) against the objects' materials, each pair's
//! coefficient from a published table, applied per contact manifold by
//! [`MaterialHooks`].
//!
//! The coefficients were fixed before the beam was measured: each is the
//! midpoint of the dry, static range its source gives. `GetSpec` lists
//! them pair by pair, with the range and the source, so that a sweep can
//! take either end of a range.

use rapier3d::prelude::*;

/// A robot or table surface an object can touch.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Surface {
    /// The pads of the gripping (inner) faces: rubber or urethane, as real
    /// parallel grippers pad them.
    Pad,
    /// The fingertips: the fingers' bare (anodised aluminium) ends.
    Fingertip,
    /// The rest of the hand and arm: the palm, the links, the fingers'
    /// outer faces and edges (aluminium).
    Arm,
    /// The table's top (a plastic laminate), and the floor.
    Table,
}

impl Surface {
    /// Every surface, in the order `GetSpec` lists them.
    pub const ALL: [Surface; 4] = [
        Surface::Pad,
        Surface::Fingertip,
        Surface::Arm,
        Surface::Table,
    ];

    /// Its place in [`Surface::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }

    /// Its name where users see it.
    pub fn name(self) -> &'static str {
        match self {
            Surface::Pad => "pad",
            Surface::Fingertip => "fingertip",
            Surface::Arm => "arm",
            Surface::Table => "table",
        }
    }
}

/// What an object is made of: one of [`Material::ALL`], with its pairs against the robot's surfaces ([`Material::against`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Material {
    /// Dry, clean wood: the paper's seven objects.
    Wood,
}

impl Material {
    /// Every material, in the order `GetSpec` lists them.
    pub const ALL: [Material; 1] = [Material::Wood];

    /// Its place in [`Material::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }

    /// Its name where users see it (the objects file's `material`).
    pub fn name(self) -> &'static str {
        match self {
            Material::Wood => "wood",
        }
    }

    /// The material of that name.
    pub fn from_name(name: &str) -> Option<Material> {
        Material::ALL.into_iter().find(|m| m.name() == name)
    }

    /// The material's own coefficient, against itself: what an object of
    /// it has unless its objects file gives a `friction`.
    pub fn own(self) -> MaterialPair {
        match self {
            Material::Wood => WOOD_ON_WOOD,
        }
    }

    /// The published pair of this material and `surface`.
    pub fn against(self, surface: Surface) -> MaterialPair {
        match (self, surface) {
            (Material::Wood, Surface::Pad) => WOOD_ON_PAD,
            (Material::Wood, Surface::Fingertip | Surface::Arm) => WOOD_ON_METAL,
            (Material::Wood, Surface::Table) => WOOD_ON_LAMINATE,
        }
    }
}

/// One coefficient of static friction, dry, with the range its source gives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MaterialPair {
    /// The two materials, in words.
    pub pair: &'static str,
    /// The coefficient the world uses: the midpoint of `range`.
    pub coefficient: f32,
    /// The source's range (low, high).
    pub range: [f32; 2],
    /// Where the range is published.
    pub source: &'static str,
}

const ENGINEERING_TOOLBOX: &str = "The Engineering ToolBox, \"Friction and Friction Coefficients\" \
     (static, clean and dry), as reproduced in Physics Fundamentals (eCampusOntario), Appendix A, Table A.1";
const TABLETOP_MATERIALS: &str = "Landscape Facilities, \"What are the friction coefficients for \
     different tabletop materials to prevent item slippage?\" (static, items on the surface)";

/// Wood on wood (the objects' own coefficient): 0.25–0.5.
pub const WOOD_ON_WOOD: MaterialPair = MaterialPair {
    pair: "wood on wood",
    coefficient: 0.375,
    range: [0.25, 0.5],
    source: ENGINEERING_TOOLBOX,
};
/// Wood on metal (the fingertips and the rest of the hand and arm): 0.2–0.6.
pub const WOOD_ON_METAL: MaterialPair = MaterialPair {
    pair: "wood on metal (aluminium)",
    coefficient: 0.4,
    range: [0.2, 0.6],
    source: ENGINEERING_TOOLBOX,
};
/// Wood on the gripping faces' rubber pads: rubber surfaces, 0.6–1.0.
pub const WOOD_ON_PAD: MaterialPair = MaterialPair {
    pair: "wood on rubber (the gripping pads)",
    coefficient: 0.8,
    range: [0.6, 1.0],
    source: TABLETOP_MATERIALS,
};
/// Wood on a plastic laminate top: 0.2–0.4.
pub const WOOD_ON_LAMINATE: MaterialPair = MaterialPair {
    pair: "wood on plastic laminate (the table)",
    coefficient: 0.3,
    range: [0.2, 0.4],
    source: TABLETOP_MATERIALS,
};
/// The table's laminate against the hand where it reaches below the table
/// top (a geometric contact, [`crate::scene::TABLE_STIFFNESS`]): what lies on
/// a laminate top, 0.2–0.4.
pub const HAND_ON_LAMINATE: MaterialPair = MaterialPair {
    pair: "metal on plastic laminate (the hand on the table)",
    coefficient: 0.3,
    range: [0.2, 0.4],
    source: TABLETOP_MATERIALS,
};

/// How an objects file's `friction` combines with a surface (`GetSpec`
/// states it): the geometric mean of the object's coefficient and the
/// surface's own, each surface's own being the one whose geometric mean with
/// the material's own coefficient is the published pair; so the pair is the
/// published coefficient times √(friction / the material's own), and an
/// object without a `friction` (or with its material's own) gets exactly the
/// published coefficient.
pub const COMBINE_RULE: &str =
    "geometric mean: pair = published(material, surface) × sqrt(friction / own(material))";

/// The coefficients a world applies: the published ones
/// ([`Coefficients::default`]), or others for a sensitivity study (for
/// example each end of a published range; see
/// [`crate::World::set_constants`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coefficients {
    /// Wood against the pads, the fingertips, the arm and the table, in the
    /// order of [`Surface::ALL`].
    pub wood: [f32; 4],
    /// The hand on the table's laminate.
    pub hand_on_table: f32,
}

impl Default for Coefficients {
    fn default() -> Self {
        Coefficients {
            wood: Surface::ALL.map(|s| Material::Wood.against(s).coefficient),
            hand_on_table: HAND_ON_LAMINATE.coefficient,
        }
    }
}

impl Coefficients {
    /// The coefficient of `material` against `surface`.
    pub fn against(&self, material: Material, surface: Surface) -> f32 {
        match material {
            Material::Wood => self.wood[surface.index()],
        }
    }
}

/// The coefficient between an object of `material` with own coefficient
/// `friction` and `surface`, under `table`'s coefficients.
pub fn coefficient(
    table: &Coefficients,
    material: Material,
    friction: f32,
    surface: Surface,
) -> f32 {
    let published = table.against(material, surface);
    let own = material.own().coefficient;
    if friction == own {
        published
    } else {
        published * (friction / own).sqrt()
    }
}

/// What a collider is, as its `user_data` holds it for [`MaterialHooks`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Tag {
    /// A surface of one material all over.
    Surface(Surface),
    /// A finger: its inner face is a pad, its end (+x of the hand) a
    /// fingertip, the rest arm; `inner_y` is the sign of the hand's y axis
    /// its inner face looks along.
    Finger {
        /// +1 or −1.
        inner_y: i8,
    },
    /// An object's box: its material and own coefficient.
    Object(Material, f32),
}

const TAG_SURFACE: u128 = 1;
const TAG_FINGER: u128 = 2;
const TAG_OBJECT: u128 = 3;

impl Tag {
    /// As a collider's `user_data`.
    pub fn encode(self) -> u128 {
        match self {
            Tag::Surface(s) => TAG_SURFACE | (s.index() as u128) << 8,
            Tag::Finger { inner_y } => TAG_FINGER | u128::from(inner_y > 0) << 8,
            Tag::Object(m, f) => {
                TAG_OBJECT | (m.index() as u128) << 8 | u128::from(f.to_bits()) << 32
            }
        }
    }

    /// From a collider's `user_data` (None: untagged).
    pub fn decode(data: u128) -> Option<Tag> {
        let index = ((data >> 8) & 0xff) as usize;
        match data & 0xff {
            TAG_SURFACE => Surface::ALL.get(index).map(|&s| Tag::Surface(s)),
            TAG_FINGER => Some(Tag::Finger {
                inner_y: if index == 1 { 1 } else { -1 },
            }),
            TAG_OBJECT => Material::ALL
                .get(index)
                .map(|&m| Tag::Object(m, f32::from_bits((data >> 32) as u32))),
            _ => None,
        }
    }
}

/// Sets each contact manifold's friction from the two colliders' tags:
/// an object against a surface gets [`coefficient`] under its table; a
/// finger's surface is the face the contact normal leaves it by.
#[derive(Clone, Copy, Debug, Default)]
pub struct MaterialHooks {
    /// The coefficients it applies.
    pub table: Coefficients,
}

/// A normal this close to a face's (cosine) is on that face.
const ON_FACE: f32 = 0.5;

impl PhysicsHooks for MaterialHooks {
    fn modify_solver_contacts(&self, context: &mut ContactModificationContext) {
        let (Some(c1), Some(c2)) = (
            context.colliders.get(context.collider1),
            context.colliders.get(context.collider2),
        ) else {
            return;
        };
        let (t1, t2) = (Tag::decode(c1.user_data), Tag::decode(c2.user_data));
        let Some(m) = context.rigid_mut() else {
            return;
        };
        // The normal points from collider 1 to collider 2.
        let normal = *m.normal;
        let (object, other, other_collider, out_of_other) = match (t1, t2) {
            (Some(Tag::Object(mat, f)), Some(t)) => ((mat, f), t, c2, -normal),
            (Some(t), Some(Tag::Object(mat, f))) => ((mat, f), t, c1, normal),
            _ => return,
        };
        let surface = match other {
            Tag::Surface(s) => s,
            Tag::Finger { inner_y } => {
                let rotation = other_collider.position().rotation;
                let inner = rotation * (Vector::Y * f32::from(inner_y));
                if out_of_other.dot(inner) > ON_FACE {
                    Surface::Pad
                } else if out_of_other.dot(rotation * Vector::X) > ON_FACE {
                    Surface::Fingertip
                } else {
                    Surface::Arm
                }
            }
            Tag::Object(..) => return,
        };
        *m.friction = coefficient(&self.table, object.0, object.1, surface);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_coefficient_is_the_midpoint_of_its_published_range() {
        for m in Material::ALL {
            let mut pairs = vec![m.own()];
            pairs.extend(Surface::ALL.map(|s| m.against(s)));
            for p in pairs.into_iter().chain([HAND_ON_LAMINATE]) {
                let [lo, hi] = p.range;
                assert!(
                    lo < hi && (p.coefficient - (lo + hi) / 2.0).abs() < 1e-6,
                    "{p:?}"
                );
                assert!(!p.source.is_empty());
            }
        }
    }

    #[test]
    fn a_material_s_own_friction_gives_the_published_pairs_and_others_combine_by_the_geometric_mean()
     {
        let own = Material::Wood.own().coefficient;
        let published_table = Coefficients::default();
        for s in Surface::ALL {
            let published = Material::Wood.against(s).coefficient;
            assert_eq!(
                coefficient(&published_table, Material::Wood, own, s),
                published
            );
            // Four times as rough: twice the coefficient.
            let rough = coefficient(&published_table, Material::Wood, 4.0 * own, s);
            assert!((rough - 2.0 * published).abs() < 1e-6);
        }
    }

    #[test]
    fn tags_survive_a_collider_s_user_data() {
        for t in [
            Tag::Surface(Surface::Table),
            Tag::Surface(Surface::Arm),
            Tag::Finger { inner_y: 1 },
            Tag::Finger { inner_y: -1 },
            Tag::Object(Material::Wood, 0.375),
            Tag::Object(Material::Wood, 1.7),
        ] {
            assert_eq!(Tag::decode(t.encode()), Some(t));
        }
        assert_eq!(Tag::decode(0), None);
        for (i, s) in Surface::ALL.iter().enumerate() {
            assert_eq!(s.index(), i);
        }
        for (i, m) in Material::ALL.iter().enumerate() {
            assert_eq!(m.index(), i);
        }
        assert_eq!(Material::from_name("wood"), Some(Material::Wood));
        assert_eq!(Material::from_name("steel"), None);
    }
}
