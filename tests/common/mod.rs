//! Helpers shared by the solver's verification tests.
#![allow(dead_code)]

use icemill::mesh::ice::{Block, IceMesh, mesh_block};
use icemill::scene::{CohesiveMaterial, Effects, IceMaterial, Materials, SteelMaterial};
use icemill::solve::{Model, SolverOptions};

pub fn materials() -> Materials {
    Materials {
        ice: IceMaterial {
            density: 910.0,
            youngs_modulus: 5e9,
            poisson_ratio: 0.3,
            yield_stress: 200e3,
            crushed_strain: 0.35,
            failure_strain: 0.5,
            residual_yield_ratio: 0.05,
        },
        cohesive: CohesiveMaterial {
            youngs_modulus: 5e9,
            poisson_ratio: 0.3,
            tensile_strength: 500e3,
            shear_strength: 100e3,
            mode1_energy: 30.0,
            mode2_energy: 30.0,
            stiffness_factor: 20.0,
            mixed_mode_exponent: 1.0,
        },
        propeller: SteelMaterial {
            density: 7850.0,
            youngs_modulus: 200e9,
            poisson_ratio: 0.3,
        },
    }
}

pub fn effects(names: &[&str]) -> Effects {
    let mut e = Effects::default();
    for n in names {
        *e.flag_mut(n).expect("effect name") = true;
    }
    e
}

/// A block `n` elements of size `h` from the origin.
pub fn block(n: [usize; 3], h: f64, fracture: bool) -> IceMesh {
    mesh_block(
        Block {
            min: [0.0; 3],
            max: [n[0] as f64 * h, n[1] as f64 * h, n[2] as f64 * h],
        },
        h,
        fracture,
    )
}

pub fn model(mesh: &IceMesh, names: &[&str]) -> Model {
    Model::new(mesh, &materials(), effects(names), SolverOptions::default())
}

/// Nodes whose coordinate `axis` equals `value` (to 1e-12).
pub fn nodes_at(m: &Model, axis: usize, value: f64) -> Vec<u32> {
    (0..m.node_count() as u32)
        .filter(|&n| (m.x0[n as usize][axis] - value).abs() < 1e-12)
        .collect()
}
