#pragma once
/// The protocol's per-scene methods as a table: reads answer from a Scene as it is; edits change
/// a copy of its state and posture (EditContext) which SceneService then solves, journals and
/// commits — or throws away when anything fails, so a rejected edit changes nothing. Every
/// handler validates all of its params before changing anything and throws FieldError (bad or
/// unknown field; field path in the error) or rpc::Error.

#include <string_view>
#include <variant>

#include <nlohmann/json.hpp>

#include "net/rpc.hpp"
#include "scene/scene.hpp"

namespace stance {

/// What an edit handler works on: copies that become the scene's state on success.
struct EditContext {
  const Scene& scene;            ///< the scene before the edit (read only)
  const nlohmann::json& params;  ///< the request's params without `scene` and `rev`
  SceneState& next;              ///< the state after the edit
  Data& data;         ///< the posture after the edit (solved after the handler if `solve`)
  bool solve = true;  ///< set false by handlers that place the posture themselves
};

/// A method's result: a JSON value, or its text already written (a result that embeds a frame).
using MethodResult = std::variant<nlohmann::json, rpc::RawResult>;

struct SceneMethod {
  std::string_view name;
  /// Read: answers from the scene (edit == nullptr).
  MethodResult (*read)(const Scene& scene, const nlohmann::json& params) = nullptr;
  /// Edit: changes ctx.next / ctx.data, returns the result's method-specific fields.
  nlohmann::json (*edit)(EditContext& ctx) = nullptr;
};

/// The method named `name`, or nullptr.
const SceneMethod* find_scene_method(std::string_view name);

/// Every method name of the table, for server.hello's capabilities.
std::vector<std::string> scene_method_names();

/// figure.describe's result for a figure.
nlohmann::json describe_figure(const SceneFigure& figure);

/// scene.get's result: the whole state and the current frame.
rpc::RawResult scene_json(const Scene& scene);

/// `result` (an object) with the scene's current frame (default fields) as its `frame` member.
rpc::RawResult with_frame(const nlohmann::json& result, const Scene& scene);

}  // namespace stance
