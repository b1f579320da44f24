// A level-set grid (OpenVDB's GRID_LEVEL_SET class: signed distance, negative inside) drawn as
// the surface it describes, as OpenVDB's vdb_render does, instead of a fog: its zero
// isosurface is extracted once at load (OpenVDB volumeToMesh, isovalue 0, no adaptivity, so
// vertices lie on the interpolated zero crossings of the voxel edges) with per-vertex normals
// from the level set's gradient, and rendered by the renderer's surface path (Embree). No
// OpenVDB in this header.
#pragma once

#include <cstddef>

#include "core/triangle_mesh.h"

namespace mfrt::volume {

class Volume;

/// True when field `field` of `volume` is a float grid of OpenVDB's level-set class.
bool isLevelSet(const Volume& volume, std::size_t field);

/// The zero isosurface of float field `field` of `volume`, world space: triangles (quads
/// split in two) and unit normals, the normalised world gradient of the field at each vertex
/// (central differences one voxel apart on the trilinear interpolant). Throws SceneError when
/// the field is no float field or has no zero crossing.
core::TriangleMesh levelSetSurface(const Volume& volume, std::size_t field);

}  // namespace mfrt::volume
