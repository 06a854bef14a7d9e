// The VLN-CE agent, in one place: action ids (habitat's), the action space size,
// and the body and sensor constants every module shares (DESIGN section 4).
// Header-only; no module spells these numbers or the action range itself.
#pragma once

namespace law::agent {

enum class Action : int { kStop = 0, kMoveForward = 1, kTurnLeft = 2, kTurnRight = 3 };
inline constexpr int kNumActions = 4;
// True for the ids 0 .. kNumActions-1 (records, labels and policy outputs are checked with it).
constexpr bool IsValidAction(int a) { return a >= 0 && a < kNumActions; }

inline constexpr float kForwardStep = 0.25f;   // metres per MOVE_FORWARD
inline constexpr float kTurnAngleDeg = 15.0f;  // per TURN_LEFT / TURN_RIGHT
inline constexpr int kMaxSteps = 500;          // actions per episode
inline constexpr float kHeight = 1.5f;         // metres
inline constexpr float kRadius = 0.1f;
inline constexpr float kSensorHeight = 1.25f;  // camera above the agent's base
inline constexpr float kHfovDeg = 90.0f;
inline constexpr float kGoalRadius = 0.5f;  // the follower and the oracles stop within this (geodesic)

}  // namespace law::agent
