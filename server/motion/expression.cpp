#include "server/motion/expression.h"

#include <cmath>
#include <deque>
#include <limits>

#include <muParser.h>

#include "common/error.h"
#include "server/motion/bound_model.h"

namespace ans::motion {

namespace {

enum class Source : uint8_t { Param, Numeric, Heading, Time, Collided, Action, Previous };

const char* const kBuiltins[] = {"heading", "time", "collided", "forward", "turn_left", "turn_right",
                                 "prev_start", "prev_forward", "prev_turn_left", "prev_turn_right"};

// Collects the names an expression uses without knowing them in advance.
double* collect(const char* name, void* user) {
  auto* names = static_cast<std::deque<std::pair<std::string, double>>*>(user);
  names->emplace_back(name, 0.0);
  return &names->back().second;
}

}  // namespace

std::vector<std::string> expression_names(const std::string& expr, const std::vector<std::string>& parameters) {
  require(!expr.empty(), "effect expression is empty");
  std::deque<std::pair<std::string, double>> vars;  // stable addresses while parsing
  try {
    mu::Parser p;
    p.SetVarFactory(collect, &vars);
    p.SetExpr(expr);
    p.Eval();
    std::vector<std::string> used;
    for (const auto& [name, ptr] : p.GetUsedVar()) used.push_back(name);
    for (const auto& q : parameters) {
      bool found = false;
      for (const auto& u : used) found |= u == q;
      require(found, "effect expression '" + expr + "': parameter '" + q + "' does not appear in it");
    }
    return used;
  } catch (const mu::Parser::exception_type& e) {
    throw Error("effect expression '" + expr + "': " + e.GetMsg());
  }
}

struct Expression::Impl {
  mu::Parser parser;
  std::vector<double> storage;  // one slot per used name
  std::vector<Source> source;
  std::vector<int> index;       // parameter / numeric column / action index
};

Expression::Expression(const std::string& expr, const std::vector<std::string>& parameters,
                       const CovariateSchema& schema)
    : impl_(std::make_unique<Impl>()) {
  const auto used = expression_names(expr, parameters);
  impl_->storage.assign(used.size(), 0.0);
  for (size_t i = 0; i < used.size(); ++i) {
    const std::string& n = used[i];
    Source s = Source::Param;
    int idx = -1;
    for (size_t k = 0; k < parameters.size(); ++k)
      if (parameters[k] == n) idx = static_cast<int>(k);
    if (idx < 0) {
      if (n == "heading") s = Source::Heading;
      else if (n == "time") s = Source::Time;
      else if (n == "collided") s = Source::Collided;
      else if (n == "forward" || n == "turn_left" || n == "turn_right") {
        s = Source::Action;
        idx = n == "forward" ? 0 : n == "turn_left" ? 1 : 2;
      } else if (n.rfind("prev_", 0) == 0 && (n == "prev_start" || n == "prev_forward" || n == "prev_turn_left" || n == "prev_turn_right")) {
        s = Source::Previous;
        idx = n == "prev_forward" ? 0 : n == "prev_turn_left" ? 1 : n == "prev_turn_right" ? 2 : 3;
      } else {
        s = Source::Numeric;
        idx = schema.numeric_index(n);
        std::string known;
        for (const char* b : kBuiltins) known += std::string(known.empty() ? "" : ", ") + b;
        require(idx >= 0, "effect expression '" + expr + "': '" + n +
                              "' is not a parameter, a numeric covariate of the logs or a built-in (" + known + ")");
      }
    }
    impl_->source.push_back(s);
    impl_->index.push_back(idx);
  }
  try {
    for (size_t i = 0; i < used.size(); ++i) impl_->parser.DefineVar(used[i], &impl_->storage[i]);
    impl_->parser.SetExpr(expr);
    impl_->parser.Eval();  // compiles to bytecode once
  } catch (const mu::Parser::exception_type& e) {
    throw Error("effect expression '" + expr + "': " + e.GetMsg());
  }
}

Expression::~Expression() = default;

double Expression::eval(const StepContext& ctx, const double* params) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto& st = impl_->storage;
  for (size_t i = 0; i < st.size(); ++i) {
    const int k = impl_->index[i];
    switch (impl_->source[i]) {
      case Source::Param: st[i] = params[k]; break;
      case Source::Numeric: st[i] = ctx.numeric[static_cast<size_t>(k)]; break;
      case Source::Heading: st[i] = ctx.heading_rad; break;
      case Source::Time: st[i] = ctx.time_s; break;
      case Source::Collided: st[i] = ctx.collided ? 1.0 : 0.0; break;
      case Source::Action: st[i] = index_of(ctx.action) == k ? 1.0 : 0.0; break;
      case Source::Previous:
        st[i] = (is_move(ctx.previous_action) ? index_of(ctx.previous_action) : 3) == k ? 1.0 : 0.0;
        break;
    }
    if (!std::isfinite(st[i])) return std::numeric_limits<double>::quiet_NaN();
  }
  try {
    return impl_->parser.Eval();
  } catch (const mu::Parser::exception_type&) {
    return std::numeric_limits<double>::quiet_NaN();
  }
}

}  // namespace ans::motion
