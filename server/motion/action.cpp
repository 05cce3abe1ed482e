#include "server/motion/action.h"

#include <cctype>
#include <string>

namespace ans::motion {

std::string_view action_name(Action a) {
  switch (a) {
    case Action::Forward: return "forward";
    case Action::TurnLeft: return "turn_left";
    case Action::TurnRight: return "turn_right";
    case Action::Stop: return "stop";
  }
  return "?";
}

std::optional<Action> parse_action(std::string_view name) {
  std::string s(name);
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (s == "forward" || s == "move_forward") return Action::Forward;
  if (s == "turn_left" || s == "left") return Action::TurnLeft;
  if (s == "turn_right" || s == "right") return Action::TurnRight;
  if (s == "stop") return Action::Stop;
  return std::nullopt;
}

}  // namespace ans::motion
