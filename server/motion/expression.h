#pragma once
// A user-defined effect value: an expression over covariates and fitted parameters (muparser), e.g.
// "a * payload_kg^2". Names it may use: its parameters, numeric covariates by column name, heading (rad), time (s),
// collided (0/1), forward / turn_left / turn_right (0/1: this step's action) and prev_start / prev_forward /
// prev_turn_left / prev_turn_right (0/1: the previous action).
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace ans::motion {

struct CovariateSchema;
struct StepContext;

// Syntax and names without a schema: throws ans::Error naming the expression and the problem. Returns the names
// the expression uses.
std::vector<std::string> expression_names(const std::string& expr, const std::vector<std::string>& parameters);

class Expression {
 public:
  // Throws ans::Error when a name is neither a parameter, a built-in nor a numeric covariate of the schema.
  Expression(const std::string& expr, const std::vector<std::string>& parameters, const CovariateSchema& schema);
  ~Expression();
  Expression(const Expression&) = delete;
  Expression& operator=(const Expression&) = delete;
  // NaN when a covariate it uses is NaN. Thread-safe (one evaluator, serialised); allocates nothing.
  double eval(const StepContext& ctx, const double* params) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  mutable std::mutex mutex_;
};

}  // namespace ans::motion
