-- strata.Array: a whole attribute as one value (runtime/lua/l_array.c). The
-- methods are raw: element-wise arithmetic checks its operands in C, where a
-- length mismatch is found anyway, and runs without a Lua wrapper per call.
local R = require "strata.registry"

local operand = "an array of the same length (or a scalar array), a number, or a table {x, y, z} of per-component numbers"

local function arith(name, what)
  R.op { kind = "Array", name = name, raw = true,
    summary = "Element-wise " .. what .. " (the same as the operator form).",
    args = { { "x", "any", doc = operand } },
    returns = { { "Array", "a new array" } },
    example = "local h2 = h:" .. name .. "(2)",
  }
end
arith("add", "a + x")
arith("sub", "a - x")
arith("mul", "a * x")
arith("div", "a / x")
arith("pow", "a ^ x")
arith("min", "minimum of a and x")
arith("max", "maximum of a and x")

R.op { kind = "Array", name = "clamp", raw = true,
  summary = "Element-wise clamp to [lo, hi].",
  args = { { "lo", "number", 0, doc = "lower bound" }, { "hi", "number", 1, doc = "upper bound" } },
  returns = { { "Array", "a new array" } },
  example = "local m = mask:clamp()",
}
R.op { kind = "Array", name = "remap", raw = true,
  summary = "Linear range map from [in_lo, in_hi] to [out_lo, out_hi] (Houdini's fit), clamped by default.",
  args = {
    { "in_lo", "number", doc = "input value that maps to out_lo" },
    { "in_hi", "number", doc = "input value that maps to out_hi" },
    { "out_lo", "number", 0, doc = "output low" },
    { "out_hi", "number", 1, doc = "output high" },
    { "clamp", "boolean", true, doc = "clamp to the output range" },
  },
  returns = { { "Array", "a new array" } },
  example = "local fade = dist:remap(0, 8)",
}
R.op { kind = "Array", name = "abs", raw = true, summary = "Element-wise absolute value.",
  returns = { { "Array", "a new array" } }, example = "local d = h:abs()" }
R.op { kind = "Array", name = "length", raw = true, summary = "Vector length of every element (a scalar array).",
  returns = { { "Array", "a new scalar array" } }, example = "local speed = v:length()" }
R.op { kind = "Array", name = "component", raw = true, summary = "One component of every element as a scalar array.",
  args = { { "k", "integer", doc = "the component, 1-based" } },
  returns = { { "Array", "a new scalar array" } }, example = "local y = P:component(2)" }
R.op { kind = "Array", name = "sum", raw = true, summary = "Per-component sums, added in a fixed order (the same for any thread count).",
  returns = { { "number", "one sum per component" } }, example = "local total = mask:sum()" }
R.op { kind = "Array", name = "range", raw = true, summary = "The minimum and maximum over all values.",
  returns = { { "number", "min" }, { "number", "max" } }, example = "local lo, hi = h:range()" }
R.op { kind = "Array", name = "map", raw = true,
  summary = "One Lua call per element, fn(i, x, ...) returning the new value: flexible but slow.",
  args = { { "fn", "function", doc = "function(i, x, ...) return value end (vector components as extra arguments)" } },
  returns = { { "Array", "a new array" } }, example = "local m = h:map(function(i, x) return x > 2 and 1 or 0 end)" }
R.op { kind = "Array", name = "totable", raw = true, summary = "All values as one flat Lua table.",
  returns = { { "table", "n * components numbers" } }, example = "local t = mask:totable()" }
R.op { kind = "Array", name = "components", raw = true, summary = "Components per element (1 to 4).",
  returns = { { "integer", "components" } }, example = "assert(N:components() == 3)" }
R.op { kind = "Array", name = "type", raw = true, summary = "\"float\" or \"int\".",
  returns = { { "string", "the element type" } }, example = "if a:type() == 'int' then ... end" }
