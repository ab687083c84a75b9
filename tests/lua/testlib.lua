-- A tiny test helper for tests/lua: check() counts, done() prints the summary
-- line and fails the run when anything failed.
local T = { passed = 0, failed = 0 }

function T.check(cond, what)
  if cond then T.passed = T.passed + 1
  else
    T.failed = T.failed + 1
    local info = debug.getinfo(2, "Sl")
    io.stderr:write(string.format("%s:%d: check failed: %s\n", info.short_src, info.currentline, what or ""))
  end
end

function T.near(a, b, tol, what) T.check(math.abs(a - b) <= (tol or 1e-6), (what or "") .. string.format(" (%g vs %g)", a, b)) end

-- expects fn to raise an error whose message contains pattern (plain text)
function T.raises(fn, text, what)
  local ok, err = pcall(fn)
  T.check(not ok and tostring(err):find(text, 1, true) ~= nil,
    (what or "error") .. ": expected an error containing '" .. text .. "', got " .. tostring(err))
end

function T.done()
  print(string.format("%d passed, %d failed", T.passed, T.failed))
  if T.failed > 0 then error(T.failed .. " checks failed", 0) end
end

return T
