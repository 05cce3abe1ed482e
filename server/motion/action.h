#pragma once
// The discrete actions of the robot, shared by the motion model, the simulator and the calibration logs.
#include <cstdint>
#include <optional>
#include <string_view>

namespace ans::motion {

enum class Action : uint8_t { Forward = 0, TurnLeft = 1, TurnRight = 2, Stop = 3 };

// Number of actions that move the robot (Forward, TurnLeft, TurnRight); they index per-action tables.
inline constexpr int kNumMoveActions = 3;

inline constexpr bool is_move(Action a) { return a != Action::Stop; }
inline constexpr int index_of(Action a) { return static_cast<int>(a); }

// "forward", "turn_left", "turn_right", "stop".
std::string_view action_name(Action a);

// Case-insensitive; accepts forward|move_forward, turn_left|left, turn_right|right, stop. nullopt otherwise.
std::optional<Action> parse_action(std::string_view name);

}  // namespace ans::motion
