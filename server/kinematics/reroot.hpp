#pragma once
/// Rooting: which site of the figure is fixed in the world. The figure is an undirected tree of
/// segments; rooting it at a site computes, in Data, the order joints are walked from there and
/// whether each is walked parent -> child or in reverse. The Model never changes.

#include "kinematics/data.hpp"
#include "kinematics/model.hpp"

namespace stance {

/// Roots the figure at `site` (-1 = the model's root segment) with that site's world pose set to
/// X_W_root. Recomputes the traversal and subtree masses, then forward kinematics and CM.
/// Throws FieldError("site", ...) for an unknown site id.
void set_root(const Model& model, Data& data, int site, const Pose& X_W_root);

/// Re-roots at `site` without moving anything: the new root keeps the world pose it has in the
/// current posture (needs up-to-date forward kinematics). World transforms are unchanged up to
/// rounding (<= 1e-12). Throws FieldError for an unknown site id.
void reroot(const Model& model, Data& data, int site);

}  // namespace stance
