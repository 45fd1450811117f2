/* rovsim tradespace explorer: vanilla JavaScript + inline SVG, no libraries, no network.
 *
 * The data block (id "rovsim-explorer-data") holds {schema, title, meta, runs}; runs[i].data is a
 * results file (tradespace.json or run.json) verbatim, all SI.  Everything below only reads it and
 * converts units for display.  Machine-readable values are kept on elements as data-si (the SI
 * number exactly as in the file), so a test can check the page against the results.
 */
(function () {
  "use strict";

  var DATA = JSON.parse(document.getElementById("rovsim-explorer-data").textContent);
  var META = DATA.meta || {};
  var RUNS = DATA.runs || [];
  var CONV = META.conversions || { inch_m: 0.0254, deg_rad: Math.PI / 180, lbm_kg: 0.45359237 };
  var PALETTE = ["#0072b2", "#d55e00", "#009e73", "#cc79a7", "#e69f00", "#56b4e9", "#7f7f7f", "#8c564b", "#000000", "#b8860b"];
  var MARKERS = ["circle", "square", "triangle", "diamond"];
  var SVGNS = "http://www.w3.org/2000/svg";

  var state = { sel: null, visible: RUNS.map(function () { return true; }), cmp: [null, null] };

  // ------------------------------------------------------------------ helpers
  function el(tag, attrs, children) {
    var e = document.createElement(tag);
    setAttrs(e, attrs);
    append(e, children);
    return e;
  }
  function sv(tag, attrs, children) {
    var e = document.createElementNS(SVGNS, tag);
    setAttrs(e, attrs);
    append(e, children);
    return e;
  }
  function setAttrs(e, attrs) {
    if (!attrs) return;
    Object.keys(attrs).forEach(function (k) {
      var v = attrs[k];
      if (v === undefined || v === null || v === false) return;
      if (k === "text") e.textContent = String(v);
      else if (k === "onclick") e.addEventListener("click", v);
      else if (k === "onchange") e.addEventListener("change", v);
      else e.setAttribute(k, v === true ? "" : String(v));
    });
  }
  function append(e, children) {
    if (children === undefined || children === null) return;
    if (!Array.isArray(children)) children = [children];
    children.forEach(function (c) {
      if (c === null || c === undefined || c === false) return;
      e.appendChild(typeof c === "string" || typeof c === "number" ? document.createTextNode(String(c)) : c);
    });
  }
  function clear(e) { while (e.firstChild) e.removeChild(e.firstChild); return e; }
  function byId(id) { return document.getElementById(id); }
  function isNum(x) { return typeof x === "number" && isFinite(x); }
  function siAttr(x) { return isNum(x) ? String(x) : ""; }
  function get(obj, path) {
    var cur = obj;
    for (var i = 0; i < path.length; i++) {
      if (cur === null || cur === undefined || typeof cur !== "object") return undefined;
      cur = cur[path[i]];
    }
    return cur;
  }

  /** A number with n significant digits, no exponent for ordinary magnitudes. */
  function sig(x, n) {
    if (!isNum(x)) return "—";
    n = n || 4;
    if (x === 0) return "0";
    var a = Math.abs(x);
    if (a >= 1e6 || a < 1e-4) return x.toExponential(n - 1).replace("e+", "e");
    var digits = Math.max(0, n - 1 - Math.floor(Math.log10(a)));
    return x.toFixed(Math.min(digits, 12));
  }
  function signed(x, n) { return isNum(x) && x > 0 ? "+" + sig(x, n) : sig(x, n); }

  var fmt = {
    length: function (m) { return isNum(m) ? sig(m * 100, 4) + " cm" : "—"; },
    lengthIn: function (m) { return isNum(m) ? sig(m / CONV.inch_m, 4) + " in" : "—"; },
    angle: function (r) { return isNum(r) ? sig(r / CONV.deg_rad, 4) + "°" : "—"; },
    mass: function (kg) { return isNum(kg) ? sig(kg, 4) + " kg" : "—"; },
    massLb: function (kg) { return isNum(kg) ? sig(kg / CONV.lbm_kg, 4) + " lb" : "—"; }
  };
  /** Display a Table 3.2 margin of the given SI unit. */
  function fmtMargin(x, unit) {
    if (!isNum(x)) return "—";
    switch (unit) {
      case "rad": return signed(x / CONV.deg_rad, 4) + "°";
      case "Pa": return signed(x / 1e6, 4) + " MPa";
      case "m": return signed(x * 1000, 4) + " mm";
      case "N": return signed(x, 4) + " N";
      case "kg": return signed(x, 4) + " kg";
      default: return signed(x, 4);
    }
  }

  function runColor(i) { return PALETTE[i % PALETTE.length]; }
  function teamsOf(run) {
    var teams = get(run, ["data", "teams"]) || [];
    return teams.filter(function (t) { return t && typeof t.team === "number"; })
      .slice().sort(function (a, b) { return a.team - b.team; });
  }
  function isFeasible(t) { return !!t && t.feasible !== false && !!t.design && isNum(t.ceslv_m_s); }
  function findTeam(i, r) {
    var run = RUNS[i];
    if (!run) return null;
    var ts = teamsOf(run);
    for (var k = 0; k < ts.length; k++) if (ts[k].team === r) return ts[k];
    return null;
  }
  /** The highest-CESLV team (the thesis's pick): run.json's best_team_ceslv, a tradespace's best_team, or computed. */
  function bestTeam(run) {
    var b = get(run, ["data", "best_team_ceslv"]);
    if (typeof b === "number") return b;
    b = get(run, ["data", "best_team"]);
    if (typeof b === "number") return b;
    var best = null;
    teamsOf(run).forEach(function (t) { if (isFeasible(t) && (!best || t.ceslv_m_s > best.ceslv_m_s)) best = t; });
    return best ? best.team : null;
  }
  /** Replicates of a simulation block that did not finish (0 when the file does not say). */
  function nUnfinished(sim) {
    var ct = sim && sim.completion_time_s;
    if (!ct) return 0;
    if (isNum(ct.n_unfinished)) return ct.n_unfinished;
    return isNum(ct.n_failed) ? ct.n_failed : 0;
  }
  function reasonsText(sim) {
    var r = get(sim, ["completion_time_s", "unfinished_reasons"]);
    if (!r || typeof r !== "object") return "";
    return Object.keys(r).sort(function (a, b) { return r[b] - r[a]; }).map(function (k) { return r[k] + " " + k; }).join(", ");
  }
  function hasSimulation(run) { return teamsOf(run).some(function (t) { return !!get(t, ["simulation", "completion_time_s"]); }); }
  /** The simulated best team: run.json's best_team_simulated; else the lowest simulated mean among teams whose
   *  every replicate finished; null when there is none. */
  function simBestTeam(run) {
    var d = run && run.data;
    if (d && Object.prototype.hasOwnProperty.call(d, "best_team_simulated")) return typeof d.best_team_simulated === "number" ? d.best_team_simulated : null;
    var b = get(run, ["data", "run", "best_team_simulated"]);
    if (typeof b === "number") return b;
    var best = null;
    teamsOf(run).forEach(function (t) {
      var m = get(t, ["simulation", "completion_time_s", "mean"]);
      if (isNum(m) && nUnfinished(t.simulation) === 0 && (!best || m < best.m)) best = { team: t.team, m: m };
    });
    return best ? best.team : null;
  }
  /** The team a run opens on: its map-fidelity recommendation, else (no map fidelity, or no team reaches
   *  P(complete) >= min_complete) its simulated best team, else its highest CESLV (as RunResult.headline_team). */
  function headlineTeam(run) {
    var fr = fidRec(run);
    if (fr && fr.team !== null) return fr.team;
    var s = simBestTeam(run);
    return s !== null ? s : bestTeam(run);
  }
  /** Decimals (in hours) that make a CI's two ends differ: 3 at least, 8 at most. */
  function ciDecimals(lo, hi) {
    var d = 3;
    if (!isNum(lo) || !isNum(hi)) return d;
    while (d < 8 && (lo / 3600).toFixed(d) === (hi / 3600).toFixed(d)) d++;
    return d;
  }
  function ciText(lo, hi) {
    if (!isNum(lo) || !isNum(hi)) return "undefined";
    var n = 4;
    while (n < 10 && sig(lo / 3600, n) === sig(hi / 3600, n)) n++;
    return sig(lo / 3600, n) + "–" + sig(hi / 3600, n) + " h";
  }
  // ------------------------------------------------------------------ map fidelity (real paths)
  /** A team's map_fidelity block (run.json of a run with map fidelity), or null. */
  function fidOf(t) { var f = t && t.map_fidelity; return f && typeof f === "object" ? f : null; }
  function fidMean(f) { return get(f, ["completion_time_s", "mean"]); }
  function pair(x) { return Array.isArray(x) ? [x[0], x[1]] : [null, null]; }
  function fidCI(f) { return pair(get(f, ["completion_time_s", "ci95"])); }
  /** The run's threshold on P(complete): the recommendation's, else a team block's, else 0.95 (rovsim's default). */
  function minComplete(run) {
    var rec = get(run, ["data", "recommendation"]);
    if (rec && isNum(rec.min_complete)) return rec.min_complete;
    var ts = teamsOf(run);
    for (var k = 0; k < ts.length; k++) { var f = fidOf(ts[k]); if (f && isNum(f.min_complete)) return f.min_complete; }
    return 0.95;
  }
  /** A team qualifies when a completion time exists and P(complete) >= the threshold (rovsim.analysis.best_team). */
  function qualifies(f, thr) { return !!f && isNum(fidMean(f)) && isNum(f.p_complete) && f.p_complete >= thr; }
  /** The map-fidelity recommendation of a run: run.json's "recommendation" read tolerantly; when the key is missing
   *  but teams carry map_fidelity blocks, the same rule applied to them (no margin CI then); null when the run has
   *  no map fidelity (the key is null, or nothing to read). */
  function fidRec(run) {
    var d = (run && run.data) || {}, thr = minComplete(run);
    var has = Object.prototype.hasOwnProperty.call(d, "recommendation");
    var rec = d.recommendation;
    if (has && (!rec || typeof rec !== "object")) return null;
    var num = function (x) { return typeof x === "number" ? x : null; };
    if (has) {
      return { team: num(rec.team), mostLikely: num(rec.most_likely), runnerUp: num(rec.runner_up), thr: thr,
        qualifying: Array.isArray(rec.qualifying) ? rec.qualifying : [], margin: rec.margin_s, marginCI: pair(rec.margin_ci95_s),
        significant: rec.margin_significant === true, fromFile: true };
    }
    var ts = teamsOf(run).filter(function (t) { return !!fidOf(t); });
    if (!ts.length) return null;
    var ok = ts.filter(function (t) { return qualifies(fidOf(t), thr); })
      .sort(function (a, b) { return fidMean(fidOf(a)) - fidMean(fidOf(b)) || a.team - b.team; });
    var likely = null;
    ts.forEach(function (t) {
      var f = fidOf(t), p = isNum(f.p_complete) ? f.p_complete : -1, m = isNum(fidMean(f)) ? fidMean(f) : Infinity;
      if (!likely || p > likely.p || (p === likely.p && m < likely.m)) likely = { team: t.team, p: p, m: m };
    });
    var best = ok.length ? ok[0].team : null, second = ok.length > 1 ? ok[1] : null;
    return { team: best, mostLikely: likely ? likely.team : null, runnerUp: second ? second.team : null, thr: thr,
      qualifying: ok.map(function (t) { return t.team; }),
      margin: second ? fidMean(fidOf(second)) - fidMean(fidOf(ok[0])) : null, marginCI: [null, null], significant: false, fromFile: false };
  }
  function hasFidelity(run) { return fidRec(run) !== null; }
  /** A threshold as written (0.95, not 0.950). */
  function thrText(x) { return isNum(x) ? String(+x.toPrecision(6)) : "—"; }
  function pctCI(ci) { return isNum(ci[0]) && isNum(ci[1]) ? pct(ci[0]) + "–" + pct(ci[1]) : "undefined"; }
  function hoursOrUndef(x, n) { return isNum(x) ? sig(x / 3600, n || 4) + " h" : "undefined"; }
  /** "mean completion time 1.063 h (95 % CI ...), P(complete) 100 % (95 % CI ...)" of one map_fidelity block. */
  function fidSummaryText(f) {
    var m = fidMean(f), ci = fidCI(f);
    return "mean completion time " + (isNum(m) ? sig(m / 3600, 4) + " h (95 % CI " + ciText(ci[0], ci[1]) + ")" : "undefined (no composed mission finished)") +
      ", P(complete) " + pct(f.p_complete) + " (95 % CI " + pctCI(pair(f.p_complete_ci95)) + ")";
  }
  /** The sentence that heads a run in History: the map-fidelity recommendation, else the simulated or CESLV pick. */
  function headlineText(i) {
    var run = RUNS[i], fr = fidRec(run);
    if (fr) {
      var thr = thrText(fr.thr);
      if (fr.team !== null) {
        var f = fidOf(findTeam(i, fr.team)), s = "Recommended: team " + fr.team + " (map fidelity), the fastest on real paths among the teams with P(complete) ≥ " + thr;
        if (f) s += ": " + fidSummaryText(f);
        if (fr.runnerUp !== null) {
          s += "; runner-up team " + fr.runnerUp + ", " + hoursOrUndef(fr.margin) + " slower";
          if (isNum(fr.marginCI[0]) && isNum(fr.marginCI[1])) s += " (95 % CI of the difference " + ciText(fr.marginCI[0], fr.marginCI[1]) + "; " + (fr.significant ? "significant" : "not significant") + " at 95 %)";
        } else s += "; no runner-up (no other team reaches the threshold)";
        return { team: fr.team, source: "map fidelity", text: s + "." };
      }
      var s2 = "No team reaches P(complete) ≥ " + thr + " (map fidelity), so none is recommended";
      if (fr.mostLikely !== null) {
        var fl = fidOf(findTeam(i, fr.mostLikely));
        s2 += "; most likely team " + fr.mostLikely + (fl ? ": " + fidSummaryText(fl) : "");
      }
      var sb = simBestTeam(run);
      if (sb !== null) s2 += ". The page opens on the fastest simulated team, " + sb;
      return { team: null, source: "map fidelity", text: s2 + "." };
    }
    var sbt = simBestTeam(run);
    if (sbt !== null) {
      var ct = get(findTeam(i, sbt), ["simulation", "completion_time_s"]) || {};
      return { team: sbt, source: "simulation", text: "No map fidelity in this run; fastest simulated team: " + sbt +
        (isNum(ct.mean) ? ", mean completion time " + sig(ct.mean / 3600, 4) + " h (95 % CI " + ciText(ct.ci95_low, ct.ci95_high) + ")" : "") + "." };
    }
    var b = bestTeam(run);
    return { team: b, source: "ceslv", text: b !== null ? "No simulated completion times in this run; highest CESLV: team " + b + "." : "No feasible team in this run." };
  }
  // ------------------------------------------------------------------ mixed teams (robot types)
  /** run.json's top-level "mixed" block (a mission with [[team.types]]; rovsim.study.mixed_run), or null. */
  function mixedOf(run) { var m = get(run, ["data", "mixed"]); return m && typeof m === "object" ? m : null; }
  function mixedTeams(mx) { return Array.isArray(mx && mx.teams) ? mx.teams.filter(function (t) { return t && typeof t === "object"; }) : []; }
  function mixedName(label) { return typeof label === "string" ? label.replace(/_/g, " ") : "—"; }
  /** "12 corer + 1 scout" (types with count 0 left out, in the file's order). */
  function countsText(counts) {
    if (!counts || typeof counts !== "object") return "—";
    var parts = Object.keys(counts).filter(function (k) { return isNum(counts[k]) && counts[k] > 0; }).map(function (k) { return counts[k] + " " + k; });
    return parts.length ? parts.join(" + ") : "no robots";
  }
  /** The mean a composition is compared with the homogeneous team on, as rovsim.study.mixed_run does: its map
   *  fidelity when the homogeneous team's number is map fidelity's (and the composition has it), else its simulation. */
  function mixedHeadMean(t, home) {
    var f = t.map_fidelity && typeof t.map_fidelity === "object" ? t.map_fidelity : null;
    if (f && home && home.source === "map fidelity") return { mean: f.mean_s, ci: pair(f.ci95_s), source: "map fidelity", why: "no composed mission finished" };
    var s = t.simulation || {};
    return { mean: s.mean_s, ci: pair(s.ci95_s), source: "simulation", why: "no replicate finished" };
  }
  /** "1.063 h (95 % CI 1.062–1.063 h)", or "undefined (why)". */
  function meanCIText(m, ci, why) {
    return isNum(m) ? sig(m / 3600, 4) + " h (95 % CI " + ciText(ci[0], ci[1]) + ")" : "undefined" + (why ? " (" + why + ")" : "");
  }
  /** "+5.599 s (+0.146 %)": a difference of completion times, in seconds below a minute, else in hours. */
  function diffText(d, rel) {
    if (!isNum(d)) return null;
    var s = Math.abs(d) < 60 ? signed(d, 4) + " s" : signed(d / 3600, 4) + " h";
    return s + (isNum(rel) ? " (" + signed(100 * rel, 3) + " %)" : "");
  }
  /** History's one-line note of a run with a mixed block. */
  function mixedNoteText(mx) {
    var home = mx.homogeneous && typeof mx.homogeneous === "object" ? mx.homogeneous : {};
    var cmp = mx.comparison && typeof mx.comparison === "object" ? mx.comparison : {};
    var hs = typeof home.source === "string" ? home.source : "source not given";
    var homeText = typeof home.team === "number" ? "homogeneous team " + home.team + ": " + meanCIText(home.mean_s, pair(home.ci95_s), "no mean") + " (" + hs + ")" : "no homogeneous team";
    var ts = mixedTeams(mx);
    if (!ts.length) return "Mixed teams: no composition was simulated" + ((mx.notes || []).length ? " (" + mx.notes.join("; ") + ")" : "") + "; " + homeText + ".";
    var parts = ts.map(function (t) {
      var m = mixedHeadMean(t, home), c = cmp[t.label], d = c && typeof c === "object" ? diffText(c.difference_s, c.relative) : null;
      return (t.label === "best" ? "best composition " : mixedName(t.label) + " ") + countsText(t.counts) + ": " + meanCIText(m.mean, m.ci, m.why) +
        (m.source !== hs ? " (" + m.source + ")" : "") + ", difference " + (d || "undefined (no finite mean on both sides)");
    });
    return "Mixed teams: " + parts.join("; ") + " vs " + homeText + ".";
  }
  function missionOf(run) {
    var m = get(run, ["data", "mission"]);
    if (m && typeof m === "object") return m;
    var ts = teamsOf(run);
    for (var k = 0; k < ts.length; k++) if (ts[k].params && typeof ts[k].params === "object") return ts[k].params;
    return null;
  }
  function runName(i) { return RUNS[i] ? RUNS[i].label : "run " + i; }
  function designLabel(i, r) { return runName(i) + " · r = " + r; }

  // ------------------------------------------------------------------ SVG chart
  function niceTicks(lo, hi, count) {
    if (!(hi > lo)) { hi = lo + 1; lo = lo - 1; }
    var span = hi - lo, step = Math.pow(10, Math.floor(Math.log10(span / count)));
    var err = span / count / step;
    if (err >= 7.5) step *= 10; else if (err >= 3.5) step *= 5; else if (err >= 1.5) step *= 2;
    var t0 = Math.floor(lo / step) * step, t1 = Math.ceil(hi / step) * step, ticks = [];
    for (var t = t0; t <= t1 + step * 1e-9; t += step) ticks.push(Math.abs(t) < step * 1e-9 ? 0 : t);
    return { ticks: ticks, lo: t0, hi: t1, step: step };
  }
  function tickText(t, step) {
    var d = Math.max(0, -Math.floor(Math.log10(step) + 1e-9));
    return t.toFixed(Math.min(d, 10));
  }
  function marker(shape, x, y, size, color, attrs) {
    var s = size, node;
    if (shape === "square") node = sv("rect", { x: x - s, y: y - s, width: 2 * s, height: 2 * s });
    else if (shape === "triangle") node = sv("path", { d: "M" + x + "," + (y - 1.2 * s) + "L" + (x + 1.1 * s) + "," + (y + 0.9 * s) + "L" + (x - 1.1 * s) + "," + (y + 0.9 * s) + "Z" });
    else if (shape === "diamond") node = sv("path", { d: "M" + x + "," + (y - 1.3 * s) + "L" + (x + 1.3 * s) + "," + y + "L" + x + "," + (y + 1.3 * s) + "L" + (x - 1.3 * s) + "," + y + "Z" });
    else if (shape === "cross") node = sv("path", { d: "M" + (x - s) + "," + (y - s) + "L" + (x + s) + "," + (y + s) + "M" + (x - s) + "," + (y + s) + "L" + (x + s) + "," + (y - s), "stroke-width": 2.2, fill: "none" });
    else node = sv("circle", { cx: x, cy: y, r: s });
    if (shape === "cross") node.setAttribute("stroke", color);
    else { node.setAttribute("fill", color); node.setAttribute("stroke", "#fff"); node.setAttribute("stroke-width", 1); }
    setAttrs(node, attrs);
    return node;
  }

  /**
   * Line chart.  spec = {id, title, xLabel, yLabel, xInteger, yZero, series: [{name, color, dash,
   * marker, cls, attrs, points: [{x, y, run, team, tip, infeasible, best}], band: [{x, lo, hi}],
   * noLine, noLegend}]}.  Points with run/team are clickable and select that design.
   */
  function lineChart(spec) {
    var W = 800, H = 400, ml = 70, mr = 250, mt = 34, mb = 50;
    var pw = W - ml - mr, ph = H - mt - mb;
    var xs = [], ys = [];
    spec.series.forEach(function (s) {
      (s.points || []).forEach(function (p) { xs.push(p.x); if (!p.infeasible && isNum(p.y)) ys.push(p.y); });
      (s.band || []).forEach(function (b) { if (isNum(b.lo)) ys.push(b.lo); if (isNum(b.hi)) ys.push(b.hi); });
    });
    var svg = sv("svg", { viewBox: "0 0 " + W + " " + H, role: "img", "aria-label": spec.title, "data-chart": spec.id });
    svg.appendChild(sv("text", { x: ml + pw / 2, y: 20, "text-anchor": "middle", "class": "title", text: spec.title }));
    if (!xs.length) {
      svg.appendChild(sv("text", { x: ml + pw / 2, y: mt + ph / 2, "text-anchor": "middle", "class": "label", text: "no data in the loaded runs" }));
      return svg;
    }
    var xlo = Math.min.apply(null, xs), xhi = Math.max.apply(null, xs);
    if (spec.xInteger) { xlo -= 0.5; xhi += 0.5; }
    var ylo = ys.length ? Math.min.apply(null, ys) : 0, yhi = ys.length ? Math.max.apply(null, ys) : 1;
    if (spec.yZero) ylo = Math.min(0, ylo);
    if (yhi === ylo) { yhi += Math.abs(yhi) * 0.1 || 1; ylo -= spec.yZero ? 0 : Math.abs(ylo) * 0.1 || 1; }
    var yt = niceTicks(ylo, yhi + (yhi - ylo) * 0.04, 6);
    var xt = spec.xInteger ? null : niceTicks(xlo, xhi, 8);
    if (xt) { xlo = xt.lo; xhi = xt.hi; }
    function X(x) { return ml + (x - xlo) / (xhi - xlo) * pw; }
    function Y(y) { return mt + ph - (y - yt.lo) / (yt.hi - yt.lo) * ph; }

    var grid = sv("g", { "class": "grid" }), axes = sv("g", { "class": "axis" });
    yt.ticks.forEach(function (t) {
      grid.appendChild(sv("line", { x1: ml, x2: ml + pw, y1: Y(t), y2: Y(t) }));
      axes.appendChild(sv("text", { x: ml - 6, y: Y(t) + 4, "text-anchor": "end", "class": "tick", text: tickText(t, yt.step) }));
    });
    var xticks = [];
    if (spec.xInteger) {
      var stepx = Math.max(1, Math.ceil((xhi - xlo) / 20));
      for (var xi = Math.ceil(xlo); xi <= xhi; xi += stepx) xticks.push(xi);
    } else xticks = xt.ticks;
    xticks.forEach(function (t) {
      axes.appendChild(sv("line", { x1: X(t), x2: X(t), y1: mt + ph, y2: mt + ph + 4 }));
      axes.appendChild(sv("text", { x: X(t), y: mt + ph + 17, "text-anchor": "middle", "class": "tick", text: spec.xInteger ? String(t) : tickText(t, xt.step) }));
    });
    axes.appendChild(sv("path", { d: "M" + ml + "," + mt + "V" + (mt + ph) + "H" + (ml + pw), fill: "none" }));
    axes.appendChild(sv("text", { x: ml + pw / 2, y: H - 10, "text-anchor": "middle", "class": "label", text: spec.xLabel }));
    axes.appendChild(sv("text", { x: 16, y: mt + ph / 2, "text-anchor": "middle", "class": "label", transform: "rotate(-90 16 " + (mt + ph / 2) + ")", text: spec.yLabel }));
    svg.appendChild(grid);
    svg.appendChild(axes);

    var legend = sv("g", { "class": "legend" }), ly = mt + 4;
    spec.series.forEach(function (s, sIdx) {
      var g = sv("g", Object.assign({ "class": s.cls || "trace" }, s.attrs || {}));
      if (s.band && s.band.length) {
        var b = s.band.filter(function (q) { return isNum(q.lo) && isNum(q.hi); }).sort(function (p, q) { return p.x - q.x; });
        if (b.length) {
          var d = "M" + b.map(function (q) { return X(q.x) + "," + Y(q.hi); }).join("L") + "L" +
            b.slice().reverse().map(function (q) { return X(q.x) + "," + Y(q.lo); }).join("L") + "Z";
          g.appendChild(sv("path", { d: d, fill: s.color, "class": "band" }));
        }
      }
      var pts = (s.points || []).filter(function (p) { return !p.infeasible && isNum(p.y); }).sort(function (p, q) { return p.x - q.x; });
      if (!s.noLine && pts.length > 1) {
        g.appendChild(sv("path", { d: "M" + pts.map(function (p) { return X(p.x) + "," + Y(p.y); }).join("L"), fill: "none", stroke: s.color, "stroke-width": 2, "stroke-dasharray": s.dash || null, "class": "line" }));
      }
      (s.points || []).forEach(function (p) {
        // Infeasible teams sit on the axis, one row per series so that runs do not hide each other.
        var y = p.infeasible || !isNum(p.y) ? mt + ph - 7 - 11 * sIdx : Y(p.y);
        var attrs = { "class": "point" + (p.infeasible ? " infeasible" : "") + (p.below ? " below" : ""), "data-x": siAttr(p.x), "data-y": siAttr(p.y) };
        var tip = p.tip || (s.name + ": " + p.x + ", " + sig(p.y, 4));
        if (p.run !== undefined) { attrs["data-run"] = p.run; attrs["data-team"] = p.team; }
        if (p.run !== undefined && !s.noClick) { attrs.tabindex = 0; attrs.role = "button"; attrs["aria-label"] = tip; }
        var m = marker(p.infeasible ? "cross" : (s.marker || "circle"), X(p.x), y, p.infeasible ? 4.5 : 4.2, s.color, attrs);
        if (p.below && !p.infeasible) { m.setAttribute("fill", "#fff"); m.setAttribute("stroke", s.color); m.setAttribute("stroke-width", 2); }  // hollow
        m.appendChild(sv("title", { text: tip }));
        if (p.run !== undefined && !s.noClick) {
          m.addEventListener("click", function () { select(p.run, p.team, true); });
          m.addEventListener("keydown", function (ev) {
            if (ev.key === "Enter" || ev.key === " ") { ev.preventDefault(); select(p.run, p.team, true); }
          });
        }
        g.appendChild(m);
        if (p.simBest && !p.infeasible) g.appendChild(sv("circle", { cx: X(p.x), cy: y, r: 9, "class": "best-ring sim", "data-team": p.team, "data-run": p.run }));
        if (p.fidBest && !p.infeasible) g.appendChild(sv("circle", { cx: X(p.x), cy: y, r: 9, "class": "best-ring fid", "data-team": p.team, "data-run": p.run }));
        if (p.best && !p.infeasible) g.appendChild(sv("circle", { cx: X(p.x), cy: y, r: p.simBest ? 12.5 : 8, "class": "best-ring ceslv", "data-team": p.team, "data-run": p.run }));
      });
      svg.appendChild(g);
      if (s.noLegend) return;
      var lx = ml + pw + 14;
      var entry = sv("g", { "class": "legend-entry" });
      if (s.band && s.band.length) entry.appendChild(sv("rect", { x: lx, y: ly - 6, width: 26, height: 12, fill: s.color, "class": "band" }));
      if (!s.noLine) entry.appendChild(sv("line", { x1: lx, x2: lx + 26, y1: ly, y2: ly, stroke: s.color, "stroke-width": 2, "stroke-dasharray": s.dash || null }));
      if (s.points && s.points.length) entry.appendChild(marker(s.marker || "circle", lx + 13, ly, 3.6, s.color));
      var shown = s.name.length > 34 ? s.name.slice(0, 33) + "…" : s.name;
      entry.appendChild(sv("text", { x: lx + 32, y: ly + 4, text: shown }, shown !== s.name ? sv("title", { text: s.name }) : null));
      legend.appendChild(entry);
      ly += 18;
    });
    if (spec.legendNote) {
      spec.legendNote.forEach(function (t) { legend.appendChild(sv("text", { x: ml + pw + 14, y: ly + 4, "class": "tick", text: t })); ly += 16; });
    }
    svg.appendChild(legend);
    if (ly + 10 > H) svg.setAttribute("viewBox", "0 0 " + W + " " + (ly + 10));  // long legends extend the figure
    return svg;
  }

  /** Horizontal bar chart. bars = [{key, label, value, color, tip, stack: [{key,label,value,color}]}]. */
  function barChart(spec) {
    var W = spec.width || 560, rowH = 24, ml = spec.labelWidth || 150, mr = 110, mt = spec.legend ? 54 : 34, mb = 44;
    var H = mt + mb + rowH * spec.bars.length, pw = W - ml - mr;
    var vals = spec.bars.map(function (b) { return isNum(b.value) ? b.value : 0; });
    var lo = Math.min(0, Math.min.apply(null, vals)), hi = Math.max(0, Math.max.apply(null, vals));
    var t = niceTicks(lo, hi === lo ? lo + 1 : hi, 5);
    function X(x) { return ml + (x - t.lo) / (t.hi - t.lo) * pw; }
    var svg = sv("svg", { viewBox: "0 0 " + W + " " + H, role: "img", "aria-label": spec.title, "data-chart": spec.id });
    svg.appendChild(sv("text", { x: W / 2, y: 20, "text-anchor": "middle", "class": "title", text: spec.title }));
    var axes = sv("g", { "class": "axis" }), grid = sv("g", { "class": "grid" });
    svg.appendChild(grid);
    t.ticks.forEach(function (v) {
      grid.appendChild(sv("line", { x1: X(v), x2: X(v), y1: mt - 4, y2: H - mb }));
      axes.appendChild(sv("text", { x: X(v), y: H - mb + 15, "text-anchor": "middle", "class": "tick", text: tickText(v, t.step) }));
    });
    axes.appendChild(sv("text", { x: ml + pw / 2, y: H - 8, "text-anchor": "middle", "class": "label", text: spec.xLabel }));
    svg.appendChild(axes);
    spec.bars.forEach(function (b, k) {
      var y = mt + k * rowH;
      var g = sv("g", { "class": "bar", "data-key": b.key, "data-si": siAttr(b.value) });
      g.appendChild(sv("text", { x: ml - 6, y: y + rowH / 2 + 4, "text-anchor": "end", "class": "bar-label", text: b.label }));
      var parts = b.stack && b.stack.length ? b.stack : [{ key: b.key, value: b.value, color: b.color, label: b.label }];
      var x0 = 0;
      parts.forEach(function (p) {
        if (!isNum(p.value)) return;
        var a = X(Math.min(x0, x0 + p.value)), w = Math.abs(X(x0 + p.value) - X(x0));
        var r = sv("rect", { x: a, y: y + 4, width: Math.max(w, 0.5), height: rowH - 8, fill: p.color || b.color, "data-part": p.key });
        r.appendChild(sv("title", { text: (p.tip || (p.label + ": " + sig(p.value, 4))) }));
        g.appendChild(r);
        x0 += p.value;
      });
      g.appendChild(sv("text", { x: X(Math.max(0, isNum(b.value) ? b.value : 0)) + 5, y: y + rowH / 2 + 4, "class": "bar-label", text: b.valueText || sig(b.value, 4) }));
      svg.appendChild(g);
    });
    if (spec.legend) {
      var lg = sv("g", { "class": "legend" }), lx = ml;
      spec.legend.forEach(function (e) {
        lg.appendChild(sv("rect", { x: lx, y: 30, width: 10, height: 10, fill: e.color }));
        lg.appendChild(sv("text", { x: lx + 14, y: 39, text: e.label }));
        lx += 24 + 6.5 * e.label.length;
      });
      svg.appendChild(lg);
    }
    return svg;
  }

  // ------------------------------------------------------------------ runs table
  function renderRuns() {
    var box = clear(byId("runs-table"));
    if (!RUNS.length) { box.appendChild(el("p", { "class": "warn", text: "No runs in this page." })); return; }
    var thead = el("thead", null, el("tr", null, ["show", "run", "kind", "mission", "overrides", "teams (feasible / total)", "recommended (map fidelity)", "fastest simulated team", "its mean completion time", "highest-CESLV team", "best CESLV", "unfinished replicates", "rovsim", "file"].map(function (h) { return el("th", { text: h }); })));
    var tbody = el("tbody");
    RUNS.forEach(function (run, i) {
      var fr = fidRec(run);
      var ts = teamsOf(run), feas = ts.filter(isFeasible).length, b = bestTeam(run), bt = b !== null ? findTeam(i, b) : null;
      var sb = simBestTeam(run), sbt = sb !== null ? findTeam(i, sb) : null, sbm = get(sbt, ["simulation", "completion_time_s"]) || {};
      var unf = ts.filter(function (t) { return nUnfinished(t.simulation) > 0; }).map(function (t) { return "team " + t.team + ": " + nUnfinished(t.simulation) + " of " + t.simulation.replicates + (reasonsText(t.simulation) ? " (" + reasonsText(t.simulation) + ")" : ""); });
      var m = missionOf(run) || {};
      var ov = (m.overrides || []).map(function (p) { return Array.isArray(p) ? p[0] + " = " + JSON.stringify(p[1]) : String(p); }).join("; ");
      var cb = el("input", { type: "checkbox", "data-run": i, checked: state.visible[i], onchange: function (ev) { state.visible[i] = ev.target.checked; renderCharts(); } });
      tbody.appendChild(el("tr", { "data-run": i }, [
        el("td", null, cb),
        el("td", null, [el("span", { "class": "swatch", style: "background:" + runColor(i) }), run.label]),
        el("td", { text: run.kind || "" }),
        el("td", { text: m.name || "—" }),
        el("td", { text: ov || "—" }),
        el("td", { "class": "num", text: feas + " / " + ts.length }),
        el("td", { "class": "num fid-rec", "data-team": fr && fr.team !== null ? fr.team : null, text: !fr ? "— (no map fidelity)" : fr.team !== null ? "team " + fr.team : "none reaches P(complete) ≥ " + thrText(fr.thr) + (fr.mostLikely !== null ? "; most likely team " + fr.mostLikely : "") }),
        el("td", { "class": "num sim-best", "data-team": sb !== null ? sb : null, text: sb !== null ? String(sb) : (hasSimulation(run) ? "none (no team finished every replicate)" : "—") }),
        el("td", { "class": "num sim-best-time", "data-si": siAttr(sbm.mean), text: isNum(sbm.mean) ? sig(sbm.mean / 3600, 4) + " h (95% CI " + ciText(sbm.ci95_low, sbm.ci95_high) + ")" : "—" }),
        el("td", { "class": "num ceslv-best", "data-team": b !== null ? b : null, text: b !== null ? String(b) : "—" }),
        el("td", { "class": "num", "data-si": siAttr(bt && bt.ceslv_m_s), text: bt && isNum(bt.ceslv_m_s) ? sig(bt.ceslv_m_s, 4) + " m/s" : "—" }),
        el("td", { "class": "unfinished", text: unf.length ? unf.join("; ") : (hasSimulation(run) ? "none" : "—") }),
        el("td", { text: get(run, ["data", "rovsim_version"]) || "—" }),
        el("td", { text: run.path || "" })
      ]));
    });
    box.appendChild(el("table", null, [thead, tbody]));
  }

  // ------------------------------------------------------------------ history
  function teamTip(i, t) {
    if (!isFeasible(t)) {
      var bl = Array.isArray(t.blocking) && t.blocking.length ? t.blocking.join(", ") : "not given";
      return runName(i) + ", r = " + t.team + ": no feasible design (blocking: " + bl + ")";
    }
    return runName(i) + ", r = " + t.team + ": CESLV " + sig(t.ceslv_m_s, 4) + " m/s, ESLV " + sig(t.eslv_m_s, 4) + " m/s";
  }
  function visibleRuns() { return RUNS.map(function (r, i) { return i; }).filter(function (i) { return state.visible[i]; }); }

  /** History's lead: one sentence per visible run (the map-fidelity recommendation when the run has it) and the
   *  map-fidelity mean completion time with its 95 % CI against team size. */
  function renderFidelityHistory() {
    var hbox = clear(byId("history-headline"));
    visibleRuns().forEach(function (i) {
      var h = headlineText(i);
      hbox.appendChild(el("p", { "class": "headline", "data-run": i, "data-team": h.team !== null ? h.team : null, "data-source": h.source },
        [el("span", { "class": "swatch", style: "background:" + runColor(i) }), RUNS.length > 1 ? runName(i) + ": " : "", el("span", { "class": "headline-text", text: h.text })]));
      var mx = mixedOf(RUNS[i]);
      if (mx) hbox.appendChild(el("p", { "class": "mixed-note", "data-run": i, "data-label": get(mixedTeams(mx)[0], ["label"]) || null },
        [el("span", { "class": "swatch", style: "background:" + runColor(i) }), RUNS.length > 1 ? runName(i) + ": " : "", el("span", { "class": "mixed-note-text", text: mixedNoteText(mx) })]));
    });
    var series = [], thrs = [];
    visibleRuns().forEach(function (i) {
      var fr = fidRec(RUNS[i]);
      if (!fr) return;
      if (thrs.indexOf(fr.thr) < 0) thrs.push(fr.thr);
      var pts = [], band = [];
      teamsOf(RUNS[i]).forEach(function (t) {
        var f = fidOf(t);
        if (!f) return;
        var m = fidMean(f), ci = fidCI(f), ok = qualifies(f, fr.thr);
        var c = f.segment_counts || {};
        var tip = runName(i) + ", r = " + t.team + ": map fidelity " + fidSummaryText(f) +
          (isNum(f.segments) ? ", " + (isNum(c.ok) ? c.ok + " of " : "") + f.segments + " segments finished" : "") +
          (ok ? "" : "; below P(complete) ≥ " + thrText(fr.thr) + ", not recommended");
        pts.push({ x: t.team, y: isNum(m) ? m / 3600 : null, infeasible: !isNum(m), below: !ok, fidBest: t.team === fr.team, run: i, team: t.team, tip: tip });
        if (isNum(ci[0]) && isNum(ci[1])) band.push({ x: t.team, lo: ci[0] / 3600, hi: ci[1] / 3600 });
      });
      if (pts.length) series.push({ name: runName(i) + ": map fidelity mean, 95% CI", color: runColor(i), cls: "trace", attrs: { "data-run": i, "data-series": "map_fidelity" }, points: pts, band: band });
    });
    var box = clear(byId("chart-history-fidelity"));
    if (series.length) {
      var thr = thrs.length === 1 ? thrText(thrs[0]) : "min_complete";
      box.appendChild(lineChart({ id: "history-fidelity", title: "Map fidelity (real paths): mean completion time against team size", xLabel: "team size r [robots]", yLabel: "completion time [h]", xInteger: true, series: series,
        legendNote: ["◎ ring: recommended team", "○ hollow: P(complete) < " + thr + ",", "   not recommended", "× no composed mission finished", "   (time undefined)"] }));
    } else if (RUNS.some(hasFidelity)) {
      box.appendChild(el("p", { "class": "hint", id: "history-fidelity-hidden", text: "The runs with map fidelity are hidden: tick them under Loaded runs to show them." }));
    } else {
      box.appendChild(el("p", { "class": "hint", id: "history-fidelity-none", text: "No loaded run has map fidelity (rovsim run computes it unless --segments 0)." }));
    }
  }

  function renderHistory() {
    renderFidelityHistory();
    var series = visibleRuns().map(function (i) {
      var b = bestTeam(RUNS[i]), sb = simBestTeam(RUNS[i]);
      return {
        name: runName(i), color: runColor(i), cls: "trace", attrs: { "data-run": i, "data-series": "ceslv" },
        points: teamsOf(RUNS[i]).map(function (t) {
          return { x: t.team, y: isFeasible(t) ? t.ceslv_m_s : null, infeasible: !isFeasible(t), run: i, team: t.team, best: t.team === b, simBest: t.team === sb, tip: teamTip(i, t) };
        })
      };
    });
    var box = clear(byId("chart-history-ceslv"));
    box.appendChild(lineChart({ id: "history-ceslv", title: "CESLV against team size, every loaded run", xLabel: "team size r [robots]", yLabel: "CESLV [m/s]", xInteger: true, yZero: true, series: series, legendNote: ["◎ bold ring: fastest simulated team", "○ thin ring: highest CESLV", "× no feasible design"] }));

    // Simulated completion times, where a run has them.
    var tseries = [];
    visibleRuns().forEach(function (i) {
      var pts = [], band = [], pc = [], pp = [], sb = simBestTeam(RUNS[i]);
      teamsOf(RUNS[i]).forEach(function (t) {
        var sim = t.simulation, ct = sim && sim.completion_time_s;
        if (!ct || typeof ct !== "object") return;
        var unf = nUnfinished(sim), unfText = unf ? ", " + unf + " of " + sim.replicates + " replicates did not finish" + (reasonsText(sim) ? " (" + reasonsText(sim) + ")" : "") : "";
        if (isNum(ct.mean)) pts.push({ x: t.team, y: ct.mean / 3600, run: i, team: t.team, simBest: t.team === sb,
          tip: runName(i) + ", r = " + t.team + ": simulated mean " + sig(ct.mean / 3600, 4) + " h" +
            (isNum(ct.ci95_low) && isNum(ct.ci95_high) ? ", 95% CI " + ciText(ct.ci95_low, ct.ci95_high) : "") +
            (isNum(sim.replicates) ? ", " + sim.replicates + " replicates" : "") + (sim.mode ? ", mode " + sim.mode : "") + unfText });
        else pts.push({ x: t.team, y: null, infeasible: true, run: i, team: t.team,
          tip: runName(i) + ", r = " + t.team + ": no replicate finished, completion time undefined" + unfText });
        if (isNum(ct.ci95_low) && isNum(ct.ci95_high)) band.push({ x: t.team, lo: ct.ci95_low / 3600, hi: ct.ci95_high / 3600 });
        if (isNum(sim.prediction_ceslv_s)) pc.push({ x: t.team, y: sim.prediction_ceslv_s / 3600, run: i, team: t.team, tip: runName(i) + ", r = " + t.team + ": CESLV prediction " + sig(sim.prediction_ceslv_s / 3600, 4) + " h" });
        if (isNum(sim.prediction_plan_s)) pp.push({ x: t.team, y: sim.prediction_plan_s / 3600, run: i, team: t.team, tip: runName(i) + ", r = " + t.team + ": plan prediction " + sig(sim.prediction_plan_s / 3600, 4) + " h" });
      });
      if (!pts.length && !band.length) return;
      tseries.push({ name: runName(i) + ": simulated mean, 95% CI", color: runColor(i), cls: "trace", attrs: { "data-run": i, "data-series": "completion" }, points: pts, band: band });
      if (pc.length) tseries.push({ name: runName(i) + ": CESLV prediction", color: runColor(i), dash: "6 4", marker: "square", cls: "prediction", attrs: { "data-run": i, "data-series": "prediction_ceslv" }, points: pc });
      if (pp.length) tseries.push({ name: runName(i) + ": plan prediction", color: runColor(i), dash: "2 3", marker: "triangle", cls: "prediction", attrs: { "data-run": i, "data-series": "prediction_plan" }, points: pp });
    });
    var tbox = clear(byId("chart-history-time"));
    if (tseries.length) {
      tbox.appendChild(lineChart({ id: "history-time", title: "Simulated mission completion time against team size", xLabel: "team size r [robots]", yLabel: "completion time [h]", xInteger: true, series: tseries, legendNote: ["◎ ring: fastest simulated team", "× no replicate finished"] }));
    } else if (RUNS.some(hasSimulation)) {
      tbox.appendChild(el("p", { "class": "hint", id: "history-time-hidden", text: "The runs with simulated completion times are hidden: tick them under Loaded runs to show them." }));
    } else {
      tbox.appendChild(el("p", { "class": "hint", id: "history-time-none", text: "No loaded run has simulated completion times (they come from rovsim run)." }));
    }
  }

  // ------------------------------------------------------------------ trends (Figs. 4.5-4.6)
  /** Colour of series k within run i: the run's colour, darker or lighter per series, so series differ by colour too. */
  function seriesColor(i, k) {
    var c = runColor(i), f = [0, -0.45, 0.4, -0.7, 0.65][k % 5];
    var rgb = [1, 3, 5].map(function (j) { return parseInt(c.slice(j, j + 2), 16); });
    rgb = rgb.map(function (v) { return Math.round(f < 0 ? v * (1 + f) : v + (255 - v) * f); });
    return "#" + rgb.map(function (v) { return ("0" + v.toString(16)).slice(-2); }).join("");
  }
  function trendSeries(i, key, name, valueFn, dash, mk, k) {
    var pts = [];
    teamsOf(RUNS[i]).forEach(function (t) {
      if (!isFeasible(t)) return;
      var y = valueFn(t.design, t);
      if (isNum(y)) pts.push({ x: t.team, y: y, run: i, team: t.team, tip: runName(i) + ", r = " + t.team + ": " + name + " " + sig(y, 4) });
    });
    return { name: runName(i) + ": " + name, color: seriesColor(i, k || 0), dash: dash, marker: mk, cls: "trace", attrs: { "data-run": i, "data-var": key }, points: pts };
  }
  function renderTrends() {
    var vis = visibleRuns();
    var wheel = vis.map(function (i) { return trendSeries(i, "d_w/B", "d_w/B", function (d) { return d.d_w / d.B; }); });
    clear(byId("chart-trend-wheel")).appendChild(lineChart({ id: "trend-wheel", title: "Wheel size to robot size, d_w/B (cf. Fig. 4.5)", xLabel: "team size r [robots]", yLabel: "d_w / B [-]", xInteger: true, series: wheel }));

    var slopes = [], obst = [], rel = [];
    var vars = [["theta_up", "θ_up"], ["theta_dn", "θ_dn"], ["h", "h"], ["L", "L"]];
    vis.forEach(function (i) {
      slopes.push(trendSeries(i, "theta_up", "θ_up", function (d) { return d.theta_up / CONV.deg_rad; }, null, "circle", 0));
      slopes.push(trendSeries(i, "theta_dn", "θ_dn", function (d) { return d.theta_dn / CONV.deg_rad; }, "6 4", "square", 1));
      obst.push(trendSeries(i, "h", "bump h", function (d) { return d.h * 100; }, null, "triangle", 0));
      obst.push(trendSeries(i, "L", "ditch L", function (d) { return d.L * 100; }, "6 4", "diamond", 1));
      var feas = teamsOf(RUNS[i]).filter(isFeasible);
      if (!feas.length) return;
      var ref = feas[0];
      vars.forEach(function (v, k) {
        var r0 = ref.design[v[0]];
        rel.push(trendSeries(i, v[0], v[1] + " / (r = " + ref.team + ")", function (d) { return isNum(r0) && r0 !== 0 ? d[v[0]] / r0 : NaN; }, ["", "6 4", "2 3", "8 3 2 3"][k] || null, MARKERS[k], k));
      });
    });
    clear(byId("chart-trend-slopes")).appendChild(lineChart({ id: "trend-slopes", title: "Largest traversable slopes (cf. Fig. 4.6)", xLabel: "team size r [robots]", yLabel: "allowable slope [deg]", xInteger: true, series: slopes }));
    clear(byId("chart-trend-obstacles")).appendChild(lineChart({ id: "trend-obstacles", title: "Largest traversable bump and ditch (cf. Fig. 4.6)", xLabel: "team size r [robots]", yLabel: "allowable size [cm]", xInteger: true, yZero: true, series: obst }));
    clear(byId("chart-trend-relative")).appendChild(lineChart({ id: "trend-relative", title: "Largest traversable obstacles relative to the smallest team", xLabel: "team size r [robots]", yLabel: "relative to smallest feasible team [-]", xInteger: true, series: rel }));
  }

  function renderCharts() {
    renderHistory();
    renderTrends();
    renderFailures();
    markSelected();
  }

  // ------------------------------------------------------------------ failures
  /** A team's simulation.reliability block (run.json of a run with failures), or null. */
  function relOf(t) { var r = get(t, ["simulation", "reliability"]); return r && typeof r === "object" ? r : null; }
  function hasReliability(run) { return teamsOf(run).some(function (t) { return !!relOf(t); }); }
  function pct(x) { return isNum(x) ? sig(100 * x, 3) + " %" : "—"; }
  function hoursText(x) { return isNum(x) ? sig(x / 3600, 4) + " h" : "—"; }
  function numCell(key, x, text) { return el("td", { "class": "num", "data-key": key, "data-si": siAttr(x), text: text }); }

  /** Empirical CDF of the completion times per team: steps of 1/n at each completed replicate, ending at P(complete). */
  function cdfChart(i, teams) {
    var W = 800, H = 400, ml = 70, mr = 170, mt = 34, mb = 50, pw = W - ml - mr, ph = H - mt - mb;
    var svg = sv("svg", { viewBox: "0 0 " + W + " " + H, role: "img", "aria-label": "completion-time CDF", "data-chart": "failures-cdf" });
    svg.appendChild(sv("text", { x: ml + pw / 2, y: 20, "text-anchor": "middle", "class": "title", text: "P(complete by t), per team (levels off at P(complete))" }));
    var all = [], deadline = null;
    teams.forEach(function (t) { var r = relOf(t); (r.completion_times_s || []).forEach(function (x) { if (isNum(x)) all.push(x / 3600); }); if (isNum(r.deadline) && r.deadline > 0) deadline = r.deadline / 3600; });
    if (deadline !== null) all.push(deadline);
    if (!all.length) {
      svg.appendChild(sv("text", { x: ml + pw / 2, y: mt + ph / 2, "text-anchor": "middle", "class": "label", text: "no replicate completed: no completion times" }));
      return svg;
    }
    var xt = niceTicks(Math.min.apply(null, all), Math.max.apply(null, all), 8), yt = niceTicks(0, 1, 5);
    function X(x) { return ml + (x - xt.lo) / (xt.hi - xt.lo) * pw; }
    function Y(y) { return mt + ph - y * ph; }
    var grid = sv("g", { "class": "grid" }), axes = sv("g", { "class": "axis" });
    yt.ticks.forEach(function (v) {
      grid.appendChild(sv("line", { x1: ml, x2: ml + pw, y1: Y(v), y2: Y(v) }));
      axes.appendChild(sv("text", { x: ml - 6, y: Y(v) + 4, "text-anchor": "end", "class": "tick", text: tickText(v, yt.step) }));
    });
    xt.ticks.forEach(function (v) {
      axes.appendChild(sv("line", { x1: X(v), x2: X(v), y1: mt + ph, y2: mt + ph + 4 }));
      axes.appendChild(sv("text", { x: X(v), y: mt + ph + 17, "text-anchor": "middle", "class": "tick", text: tickText(v, xt.step) }));
    });
    axes.appendChild(sv("path", { d: "M" + ml + "," + mt + "V" + (mt + ph) + "H" + (ml + pw), fill: "none" }));
    axes.appendChild(sv("text", { x: ml + pw / 2, y: H - 10, "text-anchor": "middle", "class": "label", text: "mission completion time [h]" }));
    axes.appendChild(sv("text", { x: 16, y: mt + ph / 2, "text-anchor": "middle", "class": "label", transform: "rotate(-90 16 " + (mt + ph / 2) + ")", text: "P(complete by t)" }));
    svg.appendChild(grid);
    svg.appendChild(axes);
    var legend = sv("g", { "class": "legend" }), ly = mt + 4;
    teams.forEach(function (t, k) {
      var r = relOf(t), ts = (r.completion_times_s || []).filter(isNum).slice().sort(function (a, b) { return a - b; });
      var n = r.n, color = PALETTE[k % PALETTE.length];
      var final = isNum(n) && n > 0 ? ts.length / n : null;
      var g = sv("g", { "class": "cdf", "data-run": i, "data-team": t.team, "data-n": siAttr(n), "data-completed": ts.length,
        "data-final": siAttr(final), "data-times": ts.map(String).join(" ") });
      if (ts.length && isNum(n) && n > 0) {
        var d = "M" + X(ts[0] / 3600) + "," + Y(0);
        ts.forEach(function (x, j) { d += "V" + Y((j + 1) / n); if (j + 1 < ts.length) d += "H" + X(ts[j + 1] / 3600); });
        d += "H" + (ml + pw);
        g.appendChild(sv("path", { d: d, fill: "none", stroke: color, "stroke-width": 1.8 }, sv("title", { text: "r = " + t.team + ": " + ts.length + " of " + n + " completed" })));
      }
      svg.appendChild(g);
      var e = sv("g", { "class": "legend-entry" });
      e.appendChild(sv("line", { x1: ml + pw + 14, x2: ml + pw + 40, y1: ly, y2: ly, stroke: color, "stroke-width": 2 }));
      e.appendChild(sv("text", { x: ml + pw + 46, y: ly + 4, text: "r = " + t.team + (ts.length ? "" : " (none completed)") }));
      legend.appendChild(e);
      ly += 18;
    });
    if (deadline !== null) {
      svg.appendChild(sv("line", { x1: X(deadline), x2: X(deadline), y1: mt, y2: mt + ph, stroke: "#000", "stroke-dasharray": "3 3", "class": "deadline", "data-si": siAttr(deadline * 3600) }));
      legend.appendChild(sv("text", { x: ml + pw + 14, y: ly + 4, "class": "tick", text: "dotted: deadline " + sig(deadline, 4) + " h" }));
      ly += 18;
    }
    svg.appendChild(legend);
    if (ly + 10 > H) svg.setAttribute("viewBox", "0 0 " + W + " " + (ly + 10));
    return svg;
  }

  function failuresTable(i, teams) {
    var dl = teams.some(function (t) { var r = relOf(t); return isNum(r.deadline) && r.deadline > 0; });
    var heads = ["r", "replicates", "P(complete)", "95% CI", "no re-plan", "completion p5", "median", "p95", "mean (completed)", "samples taken"];
    if (dl) heads = heads.concat(["P(by deadline)", "95% CI", "samples by deadline"]);
    heads = heads.concat(["robots lost", "re-plans"]);
    var rows = teams.map(function (t) {
      var r = relOf(t), ci = Array.isArray(r.p_complete_ci95) ? r.p_complete_ci95 : [null, null];
      var cells = [el("th", { text: String(t.team) }), numCell("n", r.n, String(r.n)),
        numCell("p_complete", r.p_complete, pct(r.p_complete) + (isNum(r.p_complete_se) ? " ± " + pct(r.p_complete_se) : "")),
        el("td", { "class": "num", "data-key": "p_complete_ci95", "data-lo": siAttr(ci[0]), "data-hi": siAttr(ci[1]), text: isNum(ci[0]) ? pct(ci[0]) + "–" + pct(ci[1]) : "—" }),
        numCell("nr_p_complete", r.nr_p_complete, pct(r.nr_p_complete)),
        numCell("time_p5", r.time_p5, hoursText(r.time_p5)), numCell("time_p50", r.time_p50, hoursText(r.time_p50)),
        numCell("time_p95", r.time_p95, hoursText(r.time_p95)), numCell("time_mean", r.time_mean, hoursText(r.time_mean)),
        numCell("samples_mean", r.samples_mean, isNum(r.samples_mean) ? sig(r.samples_mean, 4) + " of " + r.samples_required : "—")];
      if (dl) {
        var cd = Array.isArray(r.p_by_deadline_ci95) ? r.p_by_deadline_ci95 : [null, null];
        cells.push(numCell("p_by_deadline", r.p_by_deadline, pct(r.p_by_deadline)));
        cells.push(el("td", { "class": "num", "data-key": "p_by_deadline_ci95", "data-lo": siAttr(cd[0]), "data-hi": siAttr(cd[1]), text: isNum(cd[0]) ? pct(cd[0]) + "–" + pct(cd[1]) : "—" }));
        cells.push(numCell("samples_by_deadline_mean", r.samples_by_deadline_mean, isNum(r.samples_by_deadline_mean) ? sig(r.samples_by_deadline_mean, 4) + (isNum(r.samples_by_deadline_se) ? " ± " + sig(r.samples_by_deadline_se, 2) : "") : "—"));
      }
      cells.push(numCell("failed_mean", r.failed_mean, sig(r.failed_mean, 3)));
      cells.push(numCell("replans_mean", r.replans_mean, sig(r.replans_mean, 3)));
      return el("tr", { "data-team": t.team }, cells);
    });
    return el("table", { id: "failures-table-" + i, "class": "failures-table" }, [el("thead", null, el("tr", null, heads.map(function (h) { return el("th", { "class": "num", text: h }); }))), el("tbody", null, rows)]);
  }

  function bestList(i) {
    var blk = get(RUNS[i], ["data", "reliability"]);
    if (!blk || typeof blk !== "object" || !blk.best_teams) return null;
    var desc = blk.objectives || {}, items = [];
    Object.keys(blk.best_teams).forEach(function (k) {
      var b = blk.best_teams[k], label = desc[k] || k;
      if (!b) { items.push(el("li", { "data-key": k, "class": "none", text: label + ": — (" + (k.indexOf("deadline") >= 0 ? "no deadline set" : "no replicate completed") + ")" })); return; }
      var show = k === "time_completed" ? hoursText : (k.indexOf("p_") === 0 ? pct : function (x) { return sig(x, 4); });
      var text = label + ": ";
      if (b.all_equal) text += "every team equal (" + show(b.value) + ")";
      else {
        text += "team " + b.team + " (" + show(b.value) + ")";
        if (b.tied_with && b.tied_with.length) text += ", tied with team(s) " + b.tied_with.join(", ");
        else if (b.runner_up !== null && b.runner_up !== undefined) text += "; runner-up team " + b.runner_up + " (" + show(b.runner_up_value) + "), difference " + (b.significant ? "significant" : "not significant") + " at 95 %";
      }
      items.push(el("li", { "data-key": k, "data-team": b.all_equal ? null : b.team, "data-si": siAttr(b.value), text: text }));
    });
    return el("ul", { id: "failures-best-" + i, "class": "failures-best" }, items);
  }

  function renderFailures() {
    var sec = byId("failures"), nav = byId("nav-failures"), box = clear(byId("failures-body"));
    var idx = RUNS.map(function (r, i) { return i; }).filter(function (i) { return hasReliability(RUNS[i]); });
    sec.hidden = !idx.length;
    if (nav) nav.hidden = !idx.length;
    if (!idx.length) return;
    var shown = idx.filter(function (i) { return state.visible[i]; });
    if (!shown.length) { box.appendChild(el("p", { "class": "hint", id: "failures-hidden", text: "The runs with failures are hidden: tick them under Loaded runs to show them." })); return; }
    shown.forEach(function (i) {
      var teams = teamsOf(RUNS[i]).filter(function (t) { return !!relOf(t); });
      var wrap = el("div", { "class": "failures-run", "data-run": i });
      wrap.appendChild(el("h3", null, [el("span", { "class": "swatch", style: "background:" + runColor(i) }), runName(i)]));
      wrap.appendChild(failuresTable(i, teams));
      var bl = bestList(i);
      if (bl) { wrap.appendChild(el("p", { text: "Best team size under each objective:" })); wrap.appendChild(bl); }
      var grid = el("div", { "class": "chart-grid" });
      grid.appendChild(el("div", { "class": "chart", id: "chart-failures-cdf-" + i }, cdfChart(i, teams)));
      var pc = { name: "P(complete), re-planning (band: 95% CI)", color: runColor(i), attrs: { "data-run": i, "data-series": "p_complete" }, points: [], band: [] };
      var nr = { name: "P(complete), no re-planning", color: "#7f7f7f", dash: "5 3", marker: "square", attrs: { "data-run": i, "data-series": "nr_p_complete" }, points: [] };
      var pd = { name: "P(complete by the deadline)", color: "#d55e00", dash: "2 3", marker: "triangle", attrs: { "data-run": i, "data-series": "p_by_deadline" }, points: [] };
      teams.forEach(function (t) {
        var r = relOf(t), ci = Array.isArray(r.p_complete_ci95) ? r.p_complete_ci95 : [null, null];
        pc.points.push({ x: t.team, y: r.p_complete, run: i, team: t.team, tip: "r = " + t.team + ": P(complete) " + pct(r.p_complete) + (isNum(ci[0]) ? ", 95% CI " + pct(ci[0]) + "–" + pct(ci[1]) : "") });
        pc.band.push({ x: t.team, lo: ci[0], hi: ci[1] });
        nr.points.push({ x: t.team, y: r.nr_p_complete, run: i, team: t.team, tip: "r = " + t.team + ": no re-planning " + pct(r.nr_p_complete) });
        if (isNum(r.p_by_deadline)) pd.points.push({ x: t.team, y: r.p_by_deadline, run: i, team: t.team, tip: "r = " + t.team + ": by the deadline " + pct(r.p_by_deadline) });
      });
      var series = [pc, nr].concat(pd.points.length ? [pd] : []);
      grid.appendChild(el("div", { "class": "chart", id: "chart-failures-p-" + i }, lineChart({ id: "failures-p", title: "P(mission completes) against team size", xLabel: "team size r [robots]", yLabel: "P(complete) [-]", xInteger: true, yZero: true, series: series })));
      var sb = { name: "samples by the deadline (band: ± 2 SE)", color: runColor(i), attrs: { "data-run": i, "data-series": "samples_by_deadline" }, points: [], band: [] };
      teams.forEach(function (t) {
        var r = relOf(t);
        if (!isNum(r.samples_by_deadline_mean)) return;
        var se = isNum(r.samples_by_deadline_se) ? r.samples_by_deadline_se : 0;
        sb.points.push({ x: t.team, y: r.samples_by_deadline_mean, run: i, team: t.team, tip: "r = " + t.team + ": " + sig(r.samples_by_deadline_mean, 4) + " samples by the deadline (of " + r.samples_required + ")" });
        sb.band.push({ x: t.team, lo: r.samples_by_deadline_mean - 2 * se, hi: r.samples_by_deadline_mean + 2 * se });
      });
      if (sb.points.length) grid.appendChild(el("div", { "class": "chart", id: "chart-failures-samples-" + i }, lineChart({ id: "failures-samples", title: "Samples expected by the deadline", xLabel: "team size r [robots]", yLabel: "samples [-]", xInteger: true, yZero: true, series: [sb] })));
      wrap.appendChild(grid);
      box.appendChild(wrap);
    });
  }

  // ------------------------------------------------------------------ detail
  function card(key, label, value, text) {
    return el("div", { "class": "card", "data-key": key, "data-si": siAttr(value) }, [el("div", { "class": "k", text: label }), el("div", { "class": "v", text: text })]);
  }
  function speed(x) { return isNum(x) ? sig(x, 4) + " m/s" : "—"; }

  function designTable(t, id) {
    var rows = (META.design_variables || []).map(function (v) {
      var x = t.design ? t.design[v.key] : undefined;
      var main = v.kind === "angle" ? fmt.angle(x) : fmt.length(x);
      var alt = v.kind === "angle" ? (isNum(x) ? sig(x, 4) + " rad" : "—") : fmt.lengthIn(x);
      return el("tr", { "data-key": v.key }, [el("th", { text: v.label }), el("td", { "class": "num val", "data-si": siAttr(x), text: main }), el("td", { "class": "num", text: alt })]);
    });
    var d = t.design || {};
    if (isNum(d.d_w) && isNum(d.B)) rows.push(el("tr", { "data-key": "d_w/B" }, [el("th", { text: "Wheel size ratio d_w/B" }), el("td", { "class": "num val", "data-si": siAttr(d.d_w / d.B), text: sig(d.d_w / d.B, 4) }), el("td")]));
    return el("table", { id: id || "detail-design" }, [el("thead", null, el("tr", null, [el("th", { text: "decision variable" }), el("th", { "class": "num", text: "value" }), el("th", { "class": "num", text: "thesis units" })])), el("tbody", null, rows)]);
  }

  function marginsTable(t) {
    var margins = t.margins || {}, norm = t.normalized_margins || {};
    var active = t.active_constraints || [], violated = t.violated_constraints || [];
    var known = (META.constraints || []).map(function (c) { return c.key; });
    var list = (META.constraints || []).slice();
    Object.keys(margins).forEach(function (k) { if (known.indexOf(k) < 0) list.push({ key: k, label: k, unit: "", origin: "" }); });
    var rows = list.filter(function (c) { return c.key in margins || c.key in norm; }).map(function (c) {
      var cls = violated.indexOf(c.key) >= 0 ? "violated" : (active.indexOf(c.key) >= 0 ? "active" : null);
      var status = cls === "violated" ? el("span", { "class": "badge no", text: "violated" }) : cls === "active" ? el("span", { "class": "badge act", text: "active" }) : "";
      return el("tr", { "data-key": c.key, "class": cls }, [
        el("th", { text: c.label }),
        el("td", { "class": "num val", "data-si": siAttr(margins[c.key]), text: fmtMargin(margins[c.key], c.unit) }),
        el("td", { "class": "num norm", "data-si": siAttr(norm[c.key]), text: sig(norm[c.key], 3) }),
        el("td", null, status),
        el("td", { "class": "hint", text: c.origin || "" })
      ]);
    });
    if (!rows.length) return el("p", { "class": "hint", text: "No constraint margins in the results file." });
    return el("table", { id: "detail-margins" }, [el("thead", null, el("tr", null, ["constraint (≤ 0 satisfied)", "margin", "normalised", "", "origin"].map(function (h, k) { return el("th", { "class": k === 1 || k === 2 ? "num" : null, text: h }); }))), el("tbody", null, rows)]);
  }

  function massChart(t) {
    var m = t.masses_kg;
    if (!m || typeof m !== "object") return el("p", { "class": "hint", text: "No subsystem masses in the results file." });
    var parts = META.power_parts || [];
    var partColors = ["#f59f00", "#74b816", "#7048e8"];
    var bars = (META.masses || []).filter(function (s) { return s.key in m; }).map(function (s) {
      var b = { key: s.key, label: s.label, value: m[s.key], color: "#4c6ef5", valueText: sig(m[s.key], 3) + " kg (" + sig(m[s.key] / CONV.lbm_kg, 3) + " lb)" };
      if (s.key === "power" && parts.every(function (p) { return isNum(m[p.key]); })) {
        b.stack = parts.map(function (p, k) { return { key: p.key, label: p.label, value: m[p.key], color: partColors[k % partColors.length], tip: p.label + ": " + sig(m[p.key], 4) + " kg" }; });
      }
      return b;
    });
    var legend = [{ label: "subsystem", color: "#4c6ef5" }].concat(parts.map(function (p, k) { return { label: p.label, color: partColors[k % partColors.length] }; }));
    var chart = barChart({ id: "detail-masses", title: "Subsystem masses of one robot" + (isNum(m.robot) ? " (total " + sig(m.robot, 4) + " kg)" : ""), xLabel: "mass [kg]", bars: bars, legend: legend });
    return el("div", { id: "detail-masses", "class": "chart", "data-robot-kg": siAttr(m.robot) }, chart);
  }

  function eslvBreakdown(t) {
    var Kc = t.K_c || {}, Km = t.K_m || {}, N = t.N_per_m || {}, T = t.T_hat_s || {}, NT = t.NT_s_per_m || {};
    var classes = META.classes || [];
    if (!classes.some(function (c) { return c.key in Kc || c.key in Km || c.key in N; })) return el("p", { "class": "hint", text: "No ESLV breakdown in the results file." });
    var rows = classes.map(function (c) {
      var K = c.group === "K_c" ? Kc[c.key] : Km[c.key];
      var nt = isNum(NT[c.key]) ? NT[c.key] : (isNum(N[c.key]) && isNum(T[c.key]) ? N[c.key] * T[c.key] : null);
      return el("tr", { "data-key": c.key }, [
        el("th", { text: c.key + " — " + c.label }),
        el("td", { "class": "num n", "data-si": siAttr(N[c.key]), text: isNum(N[c.key]) ? sig(N[c.key] * 1000, 4) : "—" }),
        el("td", { "class": "num t", "data-si": siAttr(T[c.key]), text: sig(T[c.key], 4) }),
        el("td", { "class": "num nt", "data-si": siAttr(nt), text: isNum(nt) ? sig(nt * 1000, 4) : "—" }),
        el("td", { "class": "num k", "data-si": siAttr(K), text: sig(K, 4) }),
        el("td", { text: c.group })
      ]);
    });
    var v = t.nominal_velocity_m_s, kc = Kc.total, km = Km.total;
    rows.push(el("tr", { "data-key": "K_c" }, [el("th", { text: "K_c, total of crossed classes (Eq. 3.16)" }), el("td"), el("td"), el("td"), el("td", { "class": "num k", "data-si": siAttr(kc), text: sig(kc, 4) }), el("td")]));
    rows.push(el("tr", { "data-key": "K_m" }, [el("th", { text: "K_m, total of avoided classes (Eq. 3.17)" }), el("td"), el("td"), el("td"), el("td", { "class": "num k", "data-si": siAttr(km), text: sig(km, 4) }), el("td")]));
    var table = el("table", { id: "detail-eslv" }, [el("thead", null, el("tr", null, ["obstacle class", "N [1/km]", "T̂ [s]", "N·T̂ [s/km]", "share of K", "in"].map(function (h, k) { return el("th", { "class": k > 0 && k < 5 ? "num" : null, text: h }); }))), el("tbody", null, rows)]);
    var eq = isNum(v) && isNum(kc) && isNum(km)
      ? "ESLV = v (1 − K_m)/(1 + K_c) = " + sig(v, 4) + " × (1 − " + sig(km, 4) + ")/(1 + " + sig(kc, 4) + ") = " + sig(v * (1 - km) / (1 + kc), 4) + " m/s (Eq. 3.15)" + (km >= 1 ? "; K_m ≥ 1: the detour cascade diverges, no finite ESLV" : "")
      : "";
    var bars = classes.map(function (c) {
      var K = c.group === "K_c" ? Kc[c.key] : Km[c.key];
      return { key: c.key, label: c.key + ": " + c.label, value: isNum(K) ? K : 0, color: c.group === "K_c" ? "#1098ad" : "#e8590c" };
    });
    var chart = barChart({ id: "detail-eslv-chart", title: "Delay factor by obstacle class, N·T̂·v", xLabel: "contribution to K_c or K_m [-]", labelWidth: 200, width: 600, bars: bars, legend: [{ label: "crossed → K_c", color: "#1098ad" }, { label: "avoided → K_m", color: "#e8590c" }] });
    return el("div", null, [el("p", { id: "detail-eslv-equation", text: eq }), el("div", { "class": "detail-grid" }, [table, el("div", { "class": "chart" }, chart)])]);
  }

  /** Detail's "Map fidelity (real paths)" block of team t of run i (null when the run has no map fidelity). */
  function fidelityBlock(i, t) {
    var fr = fidRec(RUNS[i]), f = fidOf(t);
    if (!fr && !f) return null;
    var wrap = el("div", { id: "detail-fidelity" }, el("h3", { text: "Map fidelity (real paths)" }));
    if (!f) { wrap.appendChild(el("p", { "class": "hint", id: "detail-fidelity-none", text: "Map fidelity was not run for this team." })); return wrap; }
    var thr = fr ? fr.thr : (isNum(f.min_complete) ? f.min_complete : 0.95), ok = qualifies(f, thr);
    var status = fr && fr.team === t.team ? "Recommended: the fastest team with P(complete) ≥ " + thrText(thr)
      : ok ? "Reaches P(complete) ≥ " + thrText(thr) + (fr && fr.team !== null ? "; not the fastest (team " + fr.team + " is)" : "")
        : "Not recommended: below P(complete) ≥ " + thrText(thr) + (fr && fr.mostLikely === t.team && fr.team === null ? " (the most likely team of the run)" : "");
    wrap.appendChild(el("p", { id: "detail-fidelity-status", "class": ok ? null : "fid-below", "data-qualifies": ok ? "1" : "0", text: status + "." }));
    if (f.method) wrap.appendChild(el("p", { "class": "hint", text: String(f.method) }));
    var m = fidMean(f), ci = fidCI(f), mc = pair(get(f, ["completion_time_s", "mc_ci95"])), pci = pair(f.p_complete_ci95), sci = pair(f.p_segment_not_finished_ci95);
    var nd = ciDecimals(ci[0], ci[1]), c = f.segment_counts || {};
    function tr(key, label, si, text, extra) {
      return el("tr", { "data-key": key }, [el("th", { text: label }), el("td", Object.assign({ "class": "num val", "data-si": si === null ? null : siAttr(si), text: text }, extra || {}))]);
    }
    function ciCell(key, label, p, text) { return tr(key, label, null, text, { "data-lo": siAttr(p[0]), "data-hi": siAttr(p[1]) }); }
    var cnt = function (x) { return isNum(x) ? String(x) : "—"; };
    var rows = [
      tr("completion_time_s.mean", "mean completion time", m, isNum(m) ? (m / 3600).toFixed(nd) + " h" : "undefined (no composed mission finished)"),
      ciCell("completion_time_s.ci95", "95% CI (bootstrap over the segments)", ci, ciText(ci[0], ci[1])),
      ciCell("completion_time_s.mc_ci95", "95% CI, composition Monte Carlo only", mc, ciText(mc[0], mc[1])),
      tr("p_complete", "P(complete)", f.p_complete, pct(f.p_complete)),
      ciCell("p_complete_ci95", "P(complete), 95% CI", pci, pctCI(pci)),
      tr("p_segment_not_finished", "P(a segment does not finish)", f.p_segment_not_finished, pct(f.p_segment_not_finished)),
      ciCell("p_segment_not_finished_ci95", "P(a segment does not finish), 95% CI", sci, pctCI(sci)),
      tr("p_finished_composed", "composed missions that finished", f.p_finished_composed, pct(f.p_finished_composed)),
      tr("segments", "segments driven", f.segments, cnt(f.segments) + " of " + cnt(f.segments_requested) + " requested" + (isNum(f.segment_length_m) ? ", " + sig(f.segment_length_m, 4) + " m each" : ""),
        { "data-requested": siAttr(f.segments_requested) }),
      tr("segment_counts", "segments ok / blocked / unresolved", null, cnt(c.ok) + " ok, " + cnt(c.blocked) + " blocked, " + cnt(c.unresolved) + " unresolved",
        { "data-ok": siAttr(c.ok), "data-blocked": siAttr(c.blocked), "data-unresolved": siAttr(c.unresolved) }),
      tr("stopped", "stopped early", null, typeof f.stopped === "string" && f.stopped ? f.stopped : "no: every requested segment was driven"),
      tr("segment_eslv_m_s", "ESLV over the finished segments", f.segment_eslv_m_s, isNum(f.segment_eslv_m_s) ? sig(f.segment_eslv_m_s, 4) + " m/s" : "undefined"),
      tr("missions", "composed missions", f.missions, cnt(f.missions) + (f.mission_statuses && typeof f.mission_statuses === "object" ? " (" + Object.keys(f.mission_statuses).map(function (k) { return f.mission_statuses[k] + " " + k; }).join(", ") + ")" : "")),
      tr("n_draws", "ground draws of the plan (path segments + cross legs)", f.n_draws, cnt(f.n_draws) + " (" + cnt(f.n_path_segments) + " + " + cnt(f.n_cross_legs) + ")")
    ];
    wrap.appendChild(el("table", { id: "detail-fidelity-table" }, el("tbody", null, rows)));
    var nf = Array.isArray(f.not_finished_segments) ? f.not_finished_segments : [];
    wrap.appendChild(el("h3", { text: "Segments that did not finish" }));
    if (!nf.length) wrap.appendChild(el("p", { id: "detail-fidelity-unfinished-none", text: isNum(f.segments) ? "None: every segment driven finished." : "—" }));
    else wrap.appendChild(el("table", { id: "detail-fidelity-unfinished" }, [
      el("thead", null, el("tr", null, ["segment", "status", "verdict"].map(function (h) { return el("th", { text: h }); }))),
      el("tbody", null, nf.map(function (s) {
        return el("tr", { "data-segment": isNum(s.segment) ? s.segment : null }, [el("td", { "class": "num", text: isNum(s.segment) ? String(s.segment) : "—" }), el("td", { "class": "status", text: s.status || "—" }), el("td", { "class": "verdict", text: s.verdict || "—" })]);
      }))]));
    var pr = f.predictions && typeof f.predictions === "object" ? f.predictions : null;
    wrap.appendChild(el("h3", { text: "Predictions against map fidelity (error = prediction − map-fidelity mean)" }));
    if (!pr) { wrap.appendChild(el("p", { "class": "hint", id: "detail-fidelity-predictions-none", text: "No predictions in the results file." })); return wrap; }
    var mode = get(t, ["simulation", "mode"]) || "thesis";
    var labels = { thesis_mode: "(c) " + mode + "-mode simulation", ceslv: "(a) CESLV estimate", plan: "(b) plan-aware estimate" };
    var keys = ["thesis_mode", "ceslv", "plan"].concat(Object.keys(pr).filter(function (k) { return ["thesis_mode", "ceslv", "plan"].indexOf(k) < 0; }));
    wrap.appendChild(el("table", { id: "detail-fidelity-predictions" }, [
      el("thead", null, el("tr", null, ["prediction", "value", "error", "relative error"].map(function (h, k) { return el("th", { "class": k ? "num" : null, text: h }); }))),
      el("tbody", null, keys.filter(function (k) { return pr[k] && typeof pr[k] === "object"; }).map(function (k) {
        var p = pr[k];
        return el("tr", { "data-key": k }, [el("th", { text: labels[k] || k }),
          el("td", { "class": "num value", "data-si": siAttr(p.value_s), text: hoursOrUndef(p.value_s) }),
          el("td", { "class": "num error", "data-si": siAttr(p.error_s), text: isNum(p.error_s) ? signed(p.error_s / 3600, 4) + " h" : "undefined (no map-fidelity mean)" }),
          el("td", { "class": "num relative", "data-si": siAttr(p.relative), text: isNum(p.relative) ? signed(100 * p.relative, 3) + " %" : "undefined" })]);
      }))]));
    return wrap;
  }

  /** Detail's "Mixed teams" block of run i (null when the run has no mixed block): one row per composition and the
   *  homogeneous headline team beside them, every number as in run.json's "mixed". */
  function mixedBlock(i) {
    var mx = mixedOf(RUNS[i]);
    if (!mx) return null;
    var home = mx.homogeneous && typeof mx.homogeneous === "object" ? mx.homogeneous : {};
    var cmp = mx.comparison && typeof mx.comparison === "object" ? mx.comparison : {};
    var st = mx.settings && typeof mx.settings === "object" ? mx.settings : {};
    var wrap = el("div", { id: "detail-mixed" }, el("h3", { text: "Mixed teams (the mission's robot types)" }));
    var hs = typeof home.source === "string" ? home.source : null;
    wrap.appendChild(el("p", { id: "detail-mixed-homogeneous", "data-team": typeof home.team === "number" ? home.team : null, "data-si": siAttr(home.mean_s),
      "data-lo": siAttr(pair(home.ci95_s)[0]), "data-hi": siAttr(pair(home.ci95_s)[1]), "data-source": hs,
      text: typeof home.team === "number" ? "Homogeneous headline team: " + home.team + " robots of one design, " + meanCIText(home.mean_s, pair(home.ci95_s), "no mean") +
        " (" + (hs || "source not given") + ")" + (isNum(home.p_complete) ? ", P(complete) " + pct(home.p_complete) : "") + "."
        : "No homogeneous headline team in this run (no feasible homogeneous team), so there is nothing to compare with." }));
    wrap.appendChild(el("p", { "class": "hint", text: "Compositions searched by prediction (b) (design_mixed_team" +
      (isNum(st.starts) ? ": " + st.starts + " starts, share grid " + st.grid + ", refine " + st.refine + ", ladder " + st.ladder : "") + ")" +
      (isNum(mx.around_team) ? ", coring counts within " + (isNum(st.near) ? st.near : "?") + " of the homogeneous team " + mx.around_team : "") +
      "; each simulated with every robot's own type design and composed in map fidelity from one segment sample per type. " +
      "The scouting regime: corers plan with a sensing radius except on ground a scout has mapped (the scouts' route rule is named in the cell); the homogeneous team there has no scout. " +
      "The scout-aware plan counts on its scouts: the corers they lead are planned at full-knowledge speed, the others at κ × theirs (κ: sensing / full-knowledge ESLV, measured). " +
      "Differences are composition − homogeneous team (negative: the composition is faster)." }));
    var ts = mixedTeams(mx);
    var heads = ["composition", "robots", "(b) prediction", "simulated mean (95 % CI)", "unfinished", "map fidelity mean (95 % CI)", "P(complete)", "P(complete) with failures",
      "scouting regime mean (95 % CI)", "scouts idle mean (95 % CI)", "scouting gain", "scout-aware plan mean (95 % CI)", "difference to the homogeneous team" + (hs ? " (" + hs + ")" : ""), "difference, scouting regime"];
    function cell(cls, si, text, extra) { return el("td", Object.assign({ "class": "num " + cls, "data-si": si === null ? null : siAttr(si), text: text }, extra || {})); }
    function mci(cls, m, ci, why, note) { return cell(cls, m, meanCIText(m, ci, why) + (note ? "; " + note : ""), { "data-lo": siAttr(ci[0]), "data-hi": siAttr(ci[1]) }); }
    function diffCell(cls, c) {
      c = c && typeof c === "object" ? c : null;
      var d = c ? diffText(c.difference_s, c.relative) : null;
      return cell(cls, c ? c.difference_s : null, d || "undefined (no finite mean on both sides)", { "data-rel": c ? siAttr(c.relative) : null });
    }
    var rows = [];
    var r0 = typeof home.team === "number" ? home.team : null, t0 = r0 !== null ? findTeam(i, r0) : null;
    if (r0 !== null) {
      var s0 = get(t0, ["simulation", "completion_time_s"]) || {}, f0 = fidOf(t0), sens = home.sensing_no_scout && typeof home.sensing_no_scout === "object" ? home.sensing_no_scout : null;
      var rel0 = get(t0, ["simulation", "reliability"]);
      rows.push(el("tr", { "class": "homogeneous", "data-label": "homogeneous", "data-team": r0 }, [
        el("th", { text: "homogeneous (headline)" }),
        el("td", { "class": "counts", text: r0 + " robots of one design" }),
        cell("plan", get(t0, ["simulation", "prediction_plan_s"]), hoursOrUndef(get(t0, ["simulation", "prediction_plan_s"]))),
        mci("sim", s0.mean, [s0.ci95_low, s0.ci95_high], "no replicate finished"),
        cell("unfinished", null, t0 && t0.simulation ? nUnfinished(t0.simulation) + " of " + t0.simulation.replicates : "—"),
        f0 ? mci("fid", fidMean(f0), fidCI(f0), "no composed mission finished") : cell("fid", null, "– (map fidelity not run)"),
        cell("p-complete", f0 ? f0.p_complete : home.p_complete, pct(f0 ? f0.p_complete : home.p_complete) + (f0 && isNum(pair(f0.p_complete_ci95)[0]) ? " (95 % CI " + pctCI(pair(f0.p_complete_ci95)) + ")" : "")),
        cell("p-failures", rel0 ? rel0.p_complete : null, rel0 && isNum(rel0.p_complete) ? pct(rel0.p_complete) + " (simulation)" : "– (no failures in this run)"),
        sens ? mci("scouting", sens.mean_s, pair(sens.ci95_s), "no mission finished") : cell("scouting", null, "– (no scouting reading)"),
        cell("idle", null, "– (no scout)"), cell("gain", null, "– (no scout)"), cell("aware", null, "– (no scout)"),
        cell("diff", null, "reference"), cell("diff-scouting", null, "reference")]));
    }
    ts.forEach(function (t, k) {
      var s = t.simulation && typeof t.simulation === "object" ? t.simulation : {}, f = t.map_fidelity && typeof t.map_fidelity === "object" ? t.map_fidelity : null;
      var sc = f && f.scouting && typeof f.scouting === "object" ? f.scouting : null, idle = sc && sc.scouts_idle && typeof sc.scouts_idle === "object" ? sc.scouts_idle : null;
      var fail = f && f.failures && typeof f.failures === "object" ? f.failures : null;
      var aw = sc && sc.scout_aware && typeof sc.scout_aware === "object" ? sc.scout_aware : null;
      var nu = isNum(s.n_unfinished) ? s.n_unfinished : null, rs = s.reasons && typeof s.reasons === "object" ? Object.keys(s.reasons).map(function (w) { return s.reasons[w] + " " + w; }).join(", ") : "";
      var pcci = pair(get(f, ["composed", "p_complete", "p_complete_ci95"]));
      rows.push(el("tr", { "class": "composition", "data-label": t.label, "data-team": isNum(t.team) ? t.team : null }, [
        el("th", { text: mixedName(t.label) }),
        el("td", { "class": "counts", "data-counts": JSON.stringify(t.counts || {}), title: Array.isArray(t.robot_types) ? "robots in order: " + t.robot_types.join(", ") : null, text: countsText(t.counts) }),
        cell("plan", t.plan_time_b_s, hoursOrUndef(t.plan_time_b_s)),
        mci("sim", s.mean_s, pair(s.ci95_s), "no replicate finished"),
        cell("unfinished", nu, nu === null ? "—" : nu + " of " + (isNum(s.n) ? s.n : "?") + (nu && rs ? " (" + rs + ")" : "")),
        f ? mci("fid", f.mean_s, pair(f.ci95_s), "no composed mission finished") : cell("fid", null, "– (map fidelity not run)"),
        cell("p-complete", f ? f.p_complete : null, f ? pct(f.p_complete) + (isNum(pcci[0]) ? " (95 % CI " + pctCI(pcci) + ")" : "") : "– (map fidelity not run)"),
        cell("p-failures", fail ? fail.p_complete : null, fail ? pct(fail.p_complete) : "– (no failures in this run)"),
        sc ? mci("scouting", sc.mean_s, pair(sc.ci95_s), "no scouted mission finished", typeof sc.route === "string" ? "route " + sc.route : null) : cell("scouting", null, "– (no scouting reading)"),
        idle ? mci("idle", idle.mean_s, pair(idle.ci95_s), "no mission finished") : cell("idle", null, "– (" + (sc ? "no scout in this team" : "no scouting reading") + ")"),
        idle ? cell("gain", idle.scouting_gain_s, diffText(idle.scouting_gain_s, idle.scouting_gain_relative) || "undefined (no finite means)", { "data-rel": siAttr(idle.scouting_gain_relative) })
          : cell("gain", null, "– (" + (sc ? "no scout in this team" : "no scouting reading") + ")"),
        aw ? mci("aware", aw.mean_s, pair(aw.ci95_s), "no mission finished", isNum(aw.knowledge_factor) ? "κ " + aw.knowledge_factor.toFixed(3) : null)
          : cell("aware", null, "– (" + (idle ? "not made: more than one coring type or κ undefined" : sc ? "no scout in this team" : "no scouting reading") + ")"),
        diffCell("diff", cmp[t.label]), diffCell("diff-scouting", cmp[t.label + "_scouting"])]));
    });
    if (!ts.length) wrap.appendChild(el("p", { id: "detail-mixed-none", text: "No composition was simulated." }));
    wrap.appendChild(el("table", { id: "detail-mixed-table" }, [el("thead", null, el("tr", null, heads.map(function (h, k) { return el("th", { "class": k > 1 ? "num" : null, text: h }); }))), el("tbody", null, rows)]));
    var notes = Array.isArray(mx.notes) ? mx.notes : [];
    if (notes.length) wrap.appendChild(el("ul", { id: "detail-mixed-notes" }, notes.map(function (n) { return el("li", { text: String(n) }); })));
    return wrap;
  }

  function optimizerLine(t) {
    var parts = [];
    if (typeof t.message === "string" && t.message) parts.push(t.message);
    if (isNum(t.n_starts)) parts.push(t.n_starts + " starts" + (isNum(t.n_feasible_starts) ? " (" + t.n_feasible_starts + " feasible)" : ""));
    if (t.best_start) parts.push("best from " + t.best_start);
    if (isNum(t.n_evaluations)) parts.push(t.n_evaluations + " evaluations");
    return parts.length ? "Optimizer: " + parts.join("; ") : "";
  }

  function renderDetail() {
    var box = clear(byId("detail-body"));
    if (!state.sel) { box.appendChild(el("p", { "class": "hint", text: "Click a point on any chart to see that design." })); return; }
    var i = state.sel[0], r = state.sel[1], t = findTeam(i, r);
    if (!t) { box.appendChild(el("p", { "class": "warn", text: "No team size " + r + " in run " + runName(i) + "." })); return; }
    var feas = isFeasible(t);
    var head = el("div", { id: "detail-header", "data-run": i, "data-team": r }, [
      el("h3", null, [el("span", { "class": "swatch", style: "background:" + runColor(i) }), designLabel(i, r) + " ",
        feas ? el("span", { "class": "badge ok", text: "feasible" }) : el("span", { "class": "badge no", text: "no feasible design" })]),
      feas ? el("div", null, [
        el("button", { id: "set-compare-a", onclick: function () { setCompare(0, i, r); }, text: "Compare as A" }),
        el("button", { id: "set-compare-b", onclick: function () { setCompare(1, i, r); }, text: "Compare as B" })
      ]) : null
    ]);
    box.appendChild(head);
    var opt = optimizerLine(t);
    if (opt) box.appendChild(el("p", { id: "detail-optimizer", "class": "hint", text: opt }));
    if (!feas) {
      var bl = Array.isArray(t.blocking) ? t.blocking : [];
      box.appendChild(el("p", { id: "detail-blocking", text: "The optimizer found no feasible design for this team size. Blocking constraints: " + (bl.length ? bl.join(", ") : "not given") + "." +
        (isNum(t.max_normalized_violation) ? " Largest normalised violation: " + sig(t.max_normalized_violation, 3) + "." : "") }));
      if (!t.design) {
        var lv = t.least_violating_design;
        if (lv && typeof lv === "object") {
          box.appendChild(el("h3", { text: "Least-violating design found (infeasible)" }));
          box.appendChild(designTable({ design: lv }, "detail-least-violating"));
        }
        return;
      }
    }
    var m = t.masses_kg || {};
    box.appendChild(el("div", { "class": "cards", id: "detail-cards" }, [
      card("ceslv_m_s", "CESLV (Eq. 3.18)", t.ceslv_m_s, speed(t.ceslv_m_s)),
      card("eslv_m_s", "ESLV (Eq. 3.15)", t.eslv_m_s, speed(t.eslv_m_s)),
      card("nominal_velocity_m_s", "nominal velocity v", t.nominal_velocity_m_s, speed(t.nominal_velocity_m_s)),
      card("K_c", "K_c", get(t, ["K_c", "total"]), sig(get(t, ["K_c", "total"]), 4)),
      card("K_m", "K_m", get(t, ["K_m", "total"]), sig(get(t, ["K_m", "total"]), 4)),
      card("robot_mass_kg", "robot mass", m.robot, fmt.mass(m.robot)),
      card("team_mass_kg", "team mass", t.team_mass_kg, fmt.mass(t.team_mass_kg)),
      card("drive_power_W", "drive power", t.drive_power_W, isNum(t.drive_power_W) ? sig(t.drive_power_W, 4) + " W" : "—"),
      card("covering", "covering number η (keep-out discs)", get(t, ["covering", "total"]),
           isNum(get(t, ["covering", "total"])) ? sig(get(t, ["covering", "total"]), 3) + " (" +
             sig(100 * get(t, ["covering", "area_fraction"]), 3) + " % of the ground)" : "—")
    ]));
    var fb = fidelityBlock(i, t);
    if (fb) box.appendChild(fb);
    var mb = mixedBlock(i);
    if (mb) box.appendChild(mb);
    var left = el("div", null, [el("h3", { text: "Decision variables (Table 3.1)" }), designTable(t), el("h3", { text: "Subsystem masses" }), massChart(t)]);
    var right = el("div", null, [el("h3", { text: "Constraint margins (Table 3.2); active highlighted" }), marginsTable(t)]);
    box.appendChild(el("div", { "class": "detail-grid" }, [left, right]));
    box.appendChild(el("h3", { text: "ESLV by obstacle class (Table 3.4)" }));
    box.appendChild(eslvBreakdown(t));
    var sim = t.simulation;
    if (sim && typeof sim === "object") box.appendChild(simulationTable(sim));
  }

  function simulationTable(sim) {
    var ct = sim.completion_time_s || {};
    var unf = nUnfinished(sim);
    var fin = isNum(ct.n_finished) ? ct.n_finished : (isNum(sim.replicates) ? sim.replicates - unf : null);
    var rows = [["mode", sim.mode, null], ["replicates", sim.replicates, null],
      ["finished", fin === null ? null : fin + " of " + sim.replicates + (unf ? " (" + (reasonsText(sim) || unf + " did not finish") + ")" : ""), null]];
    [["mean", "mean completion time"], ["ci95_low", "95% CI, low"], ["ci95_high", "95% CI, high"], ["p5", "5th percentile"], ["p95", "95th percentile"]].forEach(function (k) { rows.push([k[1], ct[k[0]], "completion_time_s." + k[0]]); });
    rows.push(["CESLV prediction", sim.prediction_ceslv_s, "prediction_ceslv_s"]);
    rows.push(["plan prediction", sim.prediction_plan_s, "prediction_plan_s"]);
    var n = ciDecimals(ct.ci95_low, ct.ci95_high);
    return el("div", null, [el("h3", { text: "Simulated mission" }), el("table", { id: "detail-simulation" }, el("tbody", null, rows.filter(function (r) { return r[1] !== undefined && (r[1] !== null || r[2] === "completion_time_s.mean"); }).map(function (r) {
      var isTime = r[2] !== null;
      var text = !isTime ? String(r[1]) : (isNum(r[1]) ? (r[2].indexOf("ci95") >= 0 || r[2] === "completion_time_s.mean" ? (r[1] / 3600).toFixed(n) : sig(r[1] / 3600, 4)) + " h" : "undefined (no replicate finished)");
      return el("tr", { "data-key": r[2] || r[0] }, [el("th", { text: r[0] }), el("td", { "class": "num val", "data-si": isTime ? siAttr(r[1]) : null, text: text })]);
    })))]);
  }

  // ------------------------------------------------------------------ selection
  function markSelected() {
    var pts = document.querySelectorAll("svg .point");
    for (var k = 0; k < pts.length; k++) {
      var p = pts[k], on = state.sel && p.getAttribute("data-run") === String(state.sel[0]) && p.getAttribute("data-team") === String(state.sel[1]);
      if (on) p.classList.add("selected"); else p.classList.remove("selected");
    }
  }
  function select(i, r, scroll) {
    state.sel = [i, r];
    renderDetail();
    markSelected();
    if (scroll) { var d = byId("detail"); if (d && d.scrollIntoView) d.scrollIntoView({ block: "start" }); }
    try { history.replaceState(null, "", "#sel=" + i + ":" + r); } catch (e) { /* file:// in some browsers */ }
  }

  // ------------------------------------------------------------------ comparison
  function allDesigns() {
    var out = [];
    RUNS.forEach(function (run, i) { teamsOf(run).forEach(function (t) { if (isFeasible(t)) out.push([i, t.team]); }); });
    return out;
  }
  function setCompare(slot, i, r) {
    state.cmp[slot] = [i, r];
    renderComparison();
  }
  function renderComparison() {
    var ctl = clear(byId("comparison-controls")), body = clear(byId("comparison-body"));
    var designs = allDesigns();
    if (designs.length < 1) { body.appendChild(el("p", { "class": "hint", text: "No feasible designs to compare." })); return; }
    ["A", "B"].forEach(function (name, slot) {
      var s = el("select", { id: "compare-" + name.toLowerCase(), onchange: function (ev) { var v = ev.target.value.split(":"); setCompare(slot, +v[0], +v[1]); } });
      designs.forEach(function (d) {
        var cur = state.cmp[slot];
        s.appendChild(el("option", { value: d[0] + ":" + d[1], selected: !!cur && cur[0] === d[0] && cur[1] === d[1], text: designLabel(d[0], d[1]) }));
      });
      ctl.appendChild(el("label", null, ["Design " + name + ": ", s]));
    });
    var A = state.cmp[0] && findTeam(state.cmp[0][0], state.cmp[0][1]), B = state.cmp[1] && findTeam(state.cmp[1][0], state.cmp[1][1]);
    if (!A || !B) { body.appendChild(el("p", { "class": "hint", text: "Choose two designs." })); return; }
    function row(key, label, a, b, show, absolute) {
      var d = isNum(a) && isNum(b) ? b - a : null;
      // A percentage only where A is not near zero next to B (for a margin of 1e-10 against 0.5 it would read
      // "5e11 %"), and never for quantities whose zero is meaningful (near-zero, i.e. active, margins): absolute only.
      var rel = !absolute && isNum(d) && a !== 0 && Math.abs(a) >= 0.01 * Math.max(Math.abs(a), Math.abs(b)) ? d / Math.abs(a) : null;
      var differs = isNum(d) && d !== 0 && (!isNum(rel) || Math.abs(rel) > 0.01);
      var dtext = "—";
      if (isNum(d)) {
        dtext = d === 0 ? "0" : (d > 0 ? "+" : "") + show(d).replace(/^\+/, "");
        if (isNum(rel) && d !== 0) dtext += " (" + (rel > 0 ? "+" : "") + sig(100 * rel, 3) + " %)";
      }
      return el("tr", { "data-key": key, "class": differs ? "differs" : null }, [
        el("th", { text: label }),
        el("td", { "class": "num a", "data-si": siAttr(a), text: show(a) }),
        el("td", { "class": "num b", "data-si": siAttr(b), text: show(b) }),
        el("td", { "class": "num d", "data-si": siAttr(d), text: dtext })
      ]);
    }
    function group(title) { return el("tr", { "class": "group" }, el("th", { colspan: 4, text: title })); }
    var rows = [group("Performance")];
    rows.push(row("ceslv_m_s", "CESLV", A.ceslv_m_s, B.ceslv_m_s, speed));
    rows.push(row("eslv_m_s", "ESLV", A.eslv_m_s, B.eslv_m_s, speed));
    rows.push(row("nominal_velocity_m_s", "nominal velocity v", A.nominal_velocity_m_s, B.nominal_velocity_m_s, speed));
    rows.push(row("K_c", "K_c", get(A, ["K_c", "total"]), get(B, ["K_c", "total"]), function (x) { return sig(x, 4); }));
    rows.push(row("K_m", "K_m", get(A, ["K_m", "total"]), get(B, ["K_m", "total"]), function (x) { return sig(x, 4); }));
    rows.push(row("team_mass_kg", "team mass", A.team_mass_kg, B.team_mass_kg, fmt.mass));
    rows.push(row("drive_power_W", "drive power", A.drive_power_W, B.drive_power_W, function (x) { return isNum(x) ? sig(x, 4) + " W" : "—"; }));
    var fA = fidOf(A), fB = fidOf(B);
    if (fA || fB) {
      var ma = fA ? fidMean(fA) : null, mb = fB ? fidMean(fB) : null, cia = fA ? fidCI(fA) : [null, null], cib = fB ? fidCI(fB) : [null, null];
      var pa = fA ? pair(fA.p_complete_ci95) : [null, null], pb = fB ? pair(fB.p_complete_ci95) : [null, null];
      var nf = 4;
      [cia, cib].forEach(function (p) { if (isNum(p[0]) && isNum(p[1])) { var k = 4; while (k < 10 && sig(p[0] / 3600, k) === sig(p[1] / 3600, k)) k++; nf = Math.max(nf, k); } });
      var fh = function (x) { return isNum(x) ? sig(x / 3600, nf) + " h" : "undefined"; };
      var cnt = function (x) { return isNum(x) ? String(x) : "—"; };
      var sc = function (f, k) { return f ? get(f, ["segment_counts", k]) : null; };
      rows.push(group("Map fidelity (real paths; P(complete) differences in percentage points)"));
      rows.push(row("map_fidelity.mean", "mean completion time", ma, mb, fh));
      rows.push(row("map_fidelity.ci95_low", "95% CI, low", cia[0], cib[0], fh));
      rows.push(row("map_fidelity.ci95_high", "95% CI, high", cia[1], cib[1], fh));
      rows.push(row("map_fidelity.p_complete", "P(complete)", fA ? fA.p_complete : null, fB ? fB.p_complete : null, pct, true));
      rows.push(row("map_fidelity.p_complete_ci95_low", "P(complete), 95% CI low", pa[0], pb[0], pct, true));
      rows.push(row("map_fidelity.p_complete_ci95_high", "P(complete), 95% CI high", pa[1], pb[1], pct, true));
      rows.push(row("map_fidelity.segments", "segments driven", fA ? fA.segments : null, fB ? fB.segments : null, cnt, true));
      ["ok", "blocked", "unresolved"].forEach(function (k) { rows.push(row("map_fidelity.segments_" + k, "segments " + k, sc(fA, k), sc(fB, k), cnt, true)); });
      var st = function (f) { return !f ? "not run" : (typeof f.stopped === "string" && f.stopped ? "stopped early" : "no"); };
      rows.push(el("tr", { "data-key": "map_fidelity.stopped" }, [el("th", { text: "stopped early" }), el("td", { "class": "num a", title: fA && fA.stopped || null, text: st(fA) }), el("td", { "class": "num b", title: fB && fB.stopped || null, text: st(fB) }), el("td", { "class": "num d", text: "" })]));
    }
    var xA = mixedOf(RUNS[state.cmp[0][0]]), xB = mixedOf(RUNS[state.cmp[1][0]]);
    if (xA && xB) {
      var hA = xA.homogeneous || {}, hB = xB.homogeneous || {}, labels = [];
      mixedTeams(xA).concat(mixedTeams(xB)).forEach(function (t) { if (typeof t.label === "string" && labels.indexOf(t.label) < 0) labels.push(t.label); });
      var byLabel = function (mx, lab) { return mixedTeams(mx).filter(function (t) { return t.label === lab; })[0] || null; };
      var xh = function (x) { return isNum(x) ? sig(x / 3600, 5) + " h" : "undefined"; };
      rows.push(group("Mixed teams of the two runs (run-level: the best compositions and each run's homogeneous headline team)"));
      rows.push(el("tr", { "data-key": "mixed.homogeneous.team" }, [el("th", { text: "homogeneous headline team" }), el("td", { "class": "num a", text: typeof hA.team === "number" ? hA.team + " (" + (hA.source || "?") + ")" : "—" }), el("td", { "class": "num b", text: typeof hB.team === "number" ? hB.team + " (" + (hB.source || "?") + ")" : "—" }), el("td", { "class": "num d", text: "" })]));
      rows.push(row("mixed.homogeneous.mean", "homogeneous team, mean", hA.mean_s, hB.mean_s, xh));
      labels.forEach(function (lab) {
        var a = byLabel(xA, lab), b = byLabel(xB, lab), n = mixedName(lab);
        var cA = get(xA, ["comparison", lab]) || {}, cB = get(xB, ["comparison", lab]) || {};
        rows.push(el("tr", { "data-key": "mixed." + lab + ".counts" }, [el("th", { text: n + ": robots" }), el("td", { "class": "num a", text: a ? countsText(a.counts) : "—" }), el("td", { "class": "num b", text: b ? countsText(b.counts) : "—" }), el("td", { "class": "num d", text: "" })]));
        rows.push(row("mixed." + lab + ".simulation", n + ": simulated mean", get(a, ["simulation", "mean_s"]), get(b, ["simulation", "mean_s"]), xh));
        rows.push(row("mixed." + lab + ".map_fidelity", n + ": map fidelity mean", get(a, ["map_fidelity", "mean_s"]), get(b, ["map_fidelity", "mean_s"]), xh));
        rows.push(row("mixed." + lab + ".scouting", n + ": scouting regime mean", get(a, ["map_fidelity", "scouting", "mean_s"]), get(b, ["map_fidelity", "scouting", "mean_s"]), xh));
        rows.push(row("mixed." + lab + ".difference", n + ": difference to its homogeneous team", cA.difference_s, cB.difference_s, function (x) { return isNum(x) ? signed(x, 4) + " s" : "undefined"; }, true));
      });
    }
    if (A.simulation || B.simulation) {
      var sa = A.simulation || {}, sb = B.simulation || {}, ca = sa.completion_time_s || {}, cb = sb.completion_time_s || {};
      var lo = [ca.ci95_low, cb.ci95_low].filter(isNum), hi = [ca.ci95_high, cb.ci95_high].filter(isNum);
      var nd = 4;  // enough digits that each CI's ends differ
      [[ca.ci95_low, ca.ci95_high], [cb.ci95_low, cb.ci95_high]].forEach(function (p) {
        if (isNum(p[0]) && isNum(p[1])) { var m = 4; while (m < 10 && sig(p[0] / 3600, m) === sig(p[1] / 3600, m)) m++; nd = Math.max(nd, m); }
      });
      var hours = function (x) { return isNum(x) ? sig(x / 3600, nd) + " h" : "undefined"; };
      rows.push(group("Simulated completion time (mean of the finished replicates)"));
      rows.push(row("completion_time_s.mean", "mean completion time", ca.mean, cb.mean, hours));
      rows.push(row("completion_time_s.ci95_low", "95% CI, low", ca.ci95_low, cb.ci95_low, hours));
      rows.push(row("completion_time_s.ci95_high", "95% CI, high", ca.ci95_high, cb.ci95_high, hours));
      rows.push(row("prediction_ceslv_s", "(a) CESLV prediction", sa.prediction_ceslv_s, sb.prediction_ceslv_s, hours));
      rows.push(row("prediction_plan_s", "(b) plan-aware prediction", sa.prediction_plan_s, sb.prediction_plan_s, hours));
      var fa = isNum(sa.replicates) ? (sa.replicates - nUnfinished(sa)) + " of " + sa.replicates : "—";
      var fb = isNum(sb.replicates) ? (sb.replicates - nUnfinished(sb)) + " of " + sb.replicates : "—";
      rows.push(el("tr", { "data-key": "replicates_finished" }, [el("th", { text: "replicates finished" }), el("td", { "class": "num a", text: fa }), el("td", { "class": "num b", text: fb }), el("td", { "class": "num d", text: "" })]));
    }
    rows.push(group("Decision variables"));
    (META.design_variables || []).forEach(function (v) {
      rows.push(row("design." + v.key, v.label, get(A, ["design", v.key]), get(B, ["design", v.key]), v.kind === "angle" ? fmt.angle : fmt.length));
    });
    rows.push(group("Subsystem masses"));
    (META.masses || []).concat([{ key: "robot", label: "Robot" }]).forEach(function (s) {
      rows.push(row("masses_kg." + s.key, s.label, get(A, ["masses_kg", s.key]), get(B, ["masses_kg", s.key]), fmt.mass));
    });
    rows.push(group("Constraint margins (≤ 0 satisfied; A/B active marked *)"));
    (META.constraints || []).forEach(function (c) {
      var aAct = (A.active_constraints || []).indexOf(c.key) >= 0, bAct = (B.active_constraints || []).indexOf(c.key) >= 0;
      if (get(A, ["margins", c.key]) === undefined && get(B, ["margins", c.key]) === undefined) return;
      var na = get(A, ["normalized_margins", c.key]), nb = get(B, ["normalized_margins", c.key]);
      var nearZero = (isNum(na) && Math.abs(na) < 1e-3) || (isNum(nb) && Math.abs(nb) < 1e-3);  // 0.1 % of its scale
      rows.push(row("margins." + c.key, c.label + (aAct || bAct ? " *" + (aAct ? "A" : "") + (bAct ? "B" : "") : ""), get(A, ["margins", c.key]), get(B, ["margins", c.key]), function (x) { return fmtMargin(x, c.unit); }, nearZero));
    });
    body.appendChild(el("table", { id: "compare-table" }, [
      el("thead", null, el("tr", null, [el("th", { text: "quantity" }), el("th", { "class": "num", text: "A: " + designLabel(state.cmp[0][0], state.cmp[0][1]) }), el("th", { "class": "num", text: "B: " + designLabel(state.cmp[1][0], state.cmp[1][1]) }), el("th", { "class": "num", text: "B − A" })])),
      el("tbody", null, rows)
    ]));
  }

  // ------------------------------------------------------------------ inputs
  function inputValue(sec, name, x) {
    var u = get(META, ["mission_units", sec, name]);
    if (isNum(x) && u) return sig(x * u.factor, 5) + " " + u.unit;
    if (isNum(x)) return sig(x, 5);
    if (x === undefined || x === null) return "—";
    if (Array.isArray(x)) return x.length > 8 ? x[0] + " … " + x[x.length - 1] + " (" + x.length + ")" : x.join(", ");
    return typeof x === "object" ? JSON.stringify(x) : String(x);
  }
  function sectionTable(sec, title, runsIdx, getter) {
    var names = [];
    runsIdx.forEach(function (i) { var s = getter(i); if (s && typeof s === "object") Object.keys(s).forEach(function (k) { if (names.indexOf(k) < 0) names.push(k); }); });
    if (!names.length) return null;
    var head = el("tr", null, [el("th", { text: title })].concat(runsIdx.map(function (i) { return el("th", { "class": "num" }, [el("span", { "class": "swatch", style: "background:" + runColor(i) }), runName(i)]); })));
    var rows = names.map(function (n) {
      var vals = runsIdx.map(function (i) { var s = getter(i); return s ? s[n] : undefined; });
      var differs = vals.some(function (v) { return JSON.stringify(v) !== JSON.stringify(vals[0]); });
      return el("tr", { "data-key": sec + "." + n, "class": differs ? "differs" : null }, [el("th", { text: n })].concat(vals.map(function (v, k) {
        return el("td", { "class": "num", "data-run": runsIdx[k], "data-si": isNum(v) ? String(v) : null, text: inputValue(sec, n, v) });
      })));
    });
    return el("table", { id: "inputs-" + sec, "class": "inputs" }, [el("thead", null, head), el("tbody", null, rows)]);
  }
  function renderInputs() {
    var box = clear(byId("inputs-body"));
    var idx = RUNS.map(function (r, i) { return i; });
    if (!idx.length) return;
    box.appendChild(el("p", { "class": "hint", text: "Values that differ between runs are in bold." }));
    var main = [["terrain", "Terrain (Table 4.2)"], ["soil", "Soil (Table 4.1)"]];
    main.forEach(function (s) {
      var t = sectionTable(s[0], s[1], idx, function (i) { var m = missionOf(RUNS[i]); return m ? m[s[0]] : null; });
      box.appendChild(el("h3", { text: s[1] }));
      box.appendChild(t || el("p", { "class": "hint", text: "Not in the results files." }));
    });
    var more = el("details", { id: "inputs-more" }, el("summary", { text: "Other inputs: mass budget, delays, model readings, constants, tasks, run options" }));
    [["budget", "Budget"], ["delays", "Delays (k, t*)"], ["model", "Model readings"], ["constants", "Constants (Table E.1)"], ["tasks", "Tasks (Section 4.1)"]].forEach(function (s) {
      var t = sectionTable(s[0], s[1], idx, function (i) { var m = missionOf(RUNS[i]); return m ? m[s[0]] : null; });
      if (t) { more.appendChild(el("h3", { text: s[1] })); more.appendChild(t); }
    });
    var mt = sectionTable("mission", "Mission", idx, function (i) {
      var m = missionOf(RUNS[i]); if (!m) return null;
      return { name: m.name, source: m.source, path: m.path, overrides: (m.overrides || []).map(function (p) { return Array.isArray(p) ? p.join(" = ") : String(p); }) };
    });
    if (mt) { more.appendChild(el("h3", { text: "Mission" })); more.appendChild(mt); }
    var ot = sectionTable("options", "Run options", idx, function (i) { var o = get(RUNS[i], ["data", "options"]); return o && typeof o === "object" ? o : null; });
    if (ot) { more.appendChild(el("h3", { text: "Run options" })); more.appendChild(ot); }
    box.appendChild(more);
  }

  // ------------------------------------------------------------------ start
  function init() {
    renderRuns();
    renderCharts();
    var m = /^#sel=(\d+):(\d+)$/.exec(location.hash || "");
    var start = null;
    if (m && findTeam(+m[1], +m[2])) start = [+m[1], +m[2]];
    else if (RUNS.length && headlineTeam(RUNS[0]) !== null) start = [0, headlineTeam(RUNS[0])];
    if (start) { state.sel = start; renderDetail(); markSelected(); } else renderDetail();
    var designs = allDesigns();
    if (designs.length) {
      var h0 = RUNS.length ? headlineTeam(RUNS[0]) : null;
      state.cmp[0] = h0 !== null && isFeasible(findTeam(0, h0)) ? [0, h0] : designs[0];
      var other = null;
      // One run with both answers: compare the fastest simulated team (A) with the highest-CESLV team (B).
      var c0 = RUNS.length ? bestTeam(RUNS[0]) : null;
      if (c0 !== null && c0 !== state.cmp[0][1] && state.cmp[0][0] === 0 && isFeasible(findTeam(0, c0))) other = [0, c0];
      if (!other && RUNS.length > 1 && headlineTeam(RUNS[1]) !== null && isFeasible(findTeam(1, headlineTeam(RUNS[1])))) other = [1, headlineTeam(RUNS[1])];
      if (!other) other = designs.filter(function (d) { return d[0] !== state.cmp[0][0] || d[1] !== state.cmp[0][1]; })[0] || designs[0];
      state.cmp[1] = other;
    }
    renderComparison();
    renderInputs();
    byId("footer").textContent = "Built by rovsim " + (DATA.rovsim_version || "") + " from " + RUNS.length + " run(s); data schema " + (DATA.schema || "") + ". All numbers are from the embedded results files (SI), converted for display.";
    document.body.setAttribute("data-ready", "1");
  }

  init();
})();
