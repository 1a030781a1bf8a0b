#pragma once
// The engine's 3-vector. Eigen's fixed-size Vector3d (24 bytes, no alignment requirement, no
// heap) so that the bond and clump components (dem/parallel_bond.hpp,
// dem/clump_body.hpp, written on Eigen) take engine data without conversion. Arrays of Vec3
// are the "structure of arrays" fields of dem/particles.hpp: x, y, z of one particle are
// contiguous (one cache line per gather), each field is its own array.
#include <Eigen/Core>
#include <Eigen/Geometry>  // cross()

namespace thixodem::dem {

using Vec3 = Eigen::Vector3d;

}  // namespace thixodem::dem
