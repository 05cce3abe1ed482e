#include <gtest/gtest.h>

#include "server/motion/action.h"

using namespace ans::motion;

TEST(Action, ParsesNamesCaseInsensitively) {
  EXPECT_EQ(parse_action("forward"), Action::Forward);
  EXPECT_EQ(parse_action("MOVE_FORWARD"), Action::Forward);
  EXPECT_EQ(parse_action("Turn_Left"), Action::TurnLeft);
  EXPECT_EQ(parse_action("turn_right"), Action::TurnRight);
  EXPECT_EQ(parse_action("stop"), Action::Stop);
  EXPECT_FALSE(parse_action("jump").has_value());
  EXPECT_FALSE(parse_action("").has_value());
}

TEST(Action, NamesRoundTrip) {
  for (Action a : {Action::Forward, Action::TurnLeft, Action::TurnRight, Action::Stop})
    EXPECT_EQ(parse_action(action_name(a)), a);
}
