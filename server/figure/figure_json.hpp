#pragma once
/// Reading and writing figure files: the JSON form of a FigureSpec (format "stance.figure",
/// version 1). Lengths in metres, angles in radians, masses in kilograms, quaternions as
/// [x, y, z, w]. Only the JSON shape and types are checked here; structural validation (unit axes,
/// unknown parents, cycles, duplicate names, limits) is `build_model`'s (kinematics/model.hpp).
///
/// Layout:
///   {"format": "stance.figure", "version": 1, "name": "human",
///    "root_segment": "pelvis", "root_position": [x, y, z], "root_orientation": [x, y, z, w],
///    "default_root_site": "left_ball", "metadata": {"key": "text"}, "groups": {"g": ["name"]},
///    "segments": [{"name", "mass", "com": [x, y, z]}],
///    "joints": [{"name", "parent", "child", "position": [x, y, z], "orientation": [x, y, z, w],
///                "dofs": [{"name", "kind": "rotation"|"translation", "axis": [x, y, z],
///                          "lower", "upper", "rest"}]}],
///    "sites": [{"name", "segment", "position": [x, y, z], "orientation": [x, y, z, w]}]}
/// Optional, with their defaults: root_orientation, orientation (identity), rest (0),
/// default_root_site (""), metadata, groups (empty), sites (none). Any other key is an error.

#include <string>

#include <nlohmann/json.hpp>

#include "kinematics/figure_spec.hpp"

namespace stance {

/// Reads a figure from its JSON form. Throws FieldError(path, problem) for the first bad field,
/// with paths like `joints[12].dofs[1].axis` and problems `missing`, `expected a number`,
/// `expected a string`, `expected an array`, `expected an object`, `expected an array of 3
/// numbers`, `expected an array of 4 numbers [x, y, z, w]`, `not a finite number` (path of the
/// element, e.g. `segments[0].com[2]`), `unknown kind 'foo' (rotation, translation)`, `unknown
/// field`; `format` must be "stance.figure" and `version` 1. Never throws anything else.
FigureSpec parse_figure_json(const nlohmann::json& json);

/// Parses figure text (the contents of a figure file). Throws FieldError("", "not valid JSON:
/// ...") when the text is not JSON, else as parse_figure_json.
FigureSpec parse_figure_text(const std::string& text);

/// The JSON form of `spec`, every field written (optional ones with their values), numbers
/// written so that parse_figure_json(figure_to_json(spec)) reproduces `spec` exactly. Throws
/// FieldError(path, "not a finite number") for a NaN or infinite value, which JSON cannot hold.
nlohmann::json figure_to_json(const FigureSpec& spec);

/// The text save_figure_file writes: figure_to_json with the keys in file order (format and
/// version first), 2-space indentation and a final newline. Throws as figure_to_json.
std::string figure_to_text(const FigureSpec& spec);

/// Reads the figure file at `path`. Throws FieldError(path, "cannot open file"),
/// FieldError(path, "not valid JSON: ..."), or a field error as parse_figure_json.
FigureSpec load_figure_file(const std::string& path);

/// Writes `spec` to `path` as figure_to_text. Throws FieldError(path, "cannot open file for
/// writing") or FieldError(path, "write failed"), or as figure_to_json.
void save_figure_file(const FigureSpec& spec, const std::string& path);

}  // namespace stance
