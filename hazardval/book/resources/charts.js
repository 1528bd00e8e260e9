/* hazardval: draw the book's Vega-Lite charts so that they fit their column.
 *
 * A chart may carry usermeta.hazardval_fit, written by hazardval.book.charts:
 *   {mode: "single", width, height, min_width, aspect, overhead}
 *       one view: its width fills the column (never below min_width); with an
 *       aspect ratio the height follows the width;
 *   {mode: "grid", panel, height, columns: [4, 2, 1], overhead, gap, min_width, aspect}
 *       a flat concat of panels: the largest column count whose panels keep 3/4 of
 *       their desktop width is used, and the panels share the column width.
 * A chart may also carry usermeta.hazardval_snap, {signal name: [values]}: its range
 * sliders then stop only on those values (the grid a sweep ran), whatever the drag.
 * "overhead" is the width of axes and labels beside each plot area. The chart is drawn
 * again (only) when a window resize changes the layout. After a successful draw the
 * enclosing .hazardval-figure gets the class hazardval-drawn, which hides its static
 * image on screen (the static image stays for print and where scripts do not run).
 */
(function () {
  "use strict";

  // The plot areas grow (or shrink) so that the drawing fills the column: a grid takes
  // the most columns whose panels stay at least 3/4 of their desktop width.
  function layout(fit, available) {
    var overhead = fit.overhead || 0, gap = fit.gap || 20;
    var min = fit.min_width || 160;
    if (fit.mode === "grid") {
      var options = fit.columns || [1];
      for (var i = 0; i < options.length; i++) {
        var c = options[i];
        if (c === 1 || c * (0.75 * fit.panel + overhead) + (c - 1) * gap <= available) {
          var w = Math.floor((available - (c - 1) * gap) / c - overhead);
          return {columns: c, width: Math.max(min, w)};
        }
      }
    }
    return {columns: 0, width: Math.max(min, Math.floor(available - overhead))};
  }

  // Heights follow the width: exactly with an aspect ratio, within 0.75-1.4 times otherwise.
  function height(fit, base, width) {
    if (fit.aspect) { return Math.round(width * fit.aspect); }
    var desktop = fit.mode === "grid" ? fit.panel : fit.width;
    var ratio = Math.min(1.4, Math.max(0.75, width / (desktop || width)));
    return Math.round(base * ratio);
  }

  function sized(spec, fit, chosen) {
    var out = Object.assign({}, spec);
    if (fit.mode === "grid") {
      out.columns = chosen.columns;
      out.concat = spec.concat.map(function (panel) {
        var p = Object.assign({}, panel);
        p.width = chosen.width;
        p.height = height(fit, panel.height, chosen.width);
        return p;
      });
    } else {
      out.width = chosen.width;
      out.height = height(fit, spec.height, chosen.width);
    }
    return out;
  }

  // The width the drawing really takes beside its plot areas (axes, legends, titles),
  // learnt from a first drawing that came out wider or narrower than the column.
  function learnedOverhead(fit, chosen, drawnWidth) {
    var gap = fit.gap || 20, columns = Math.max(1, chosen.columns);
    return Math.max(0, Math.ceil((drawnWidth - (columns - 1) * gap) / columns - chosen.width));
  }

  // A slider of a snapped signal moves to the nearest value of its grid before Vega reads it:
  // the listener sits on the slider's label, in the capture phase, so it runs first.
  function snapSliders(el, spec) {
    var snaps = (spec.usermeta || {}).hazardval_snap;
    if (!snaps) { return; }
    var inputs = el.querySelectorAll('input[type="range"]');
    for (var k = 0; k < inputs.length; k++) {
      (function (input) {
        var values = snaps[input.name];
        if (!values || !values.length || input.getAttribute("data-hazardval-snap")) { return; }
        input.setAttribute("data-hazardval-snap", "1");
        var nearest = function () {
          var v = +input.value, best = values[0];
          for (var i = 1; i < values.length; i++) {
            if (Math.abs(values[i] - v) < Math.abs(best - v)) { best = values[i]; }
          }
          if (+input.value !== best) { input.value = best; }
        };
        input.parentElement.addEventListener("input", nearest, true);
        input.parentElement.addEventListener("change", nearest, true);
      })(inputs[k]);
    }
  }

  function draw(el, spec, options) {
    var fit = (spec.usermeta || {}).hazardval_fit;
    var current = null, view = null, passes = 0;
    function render() {
      var available = el.clientWidth;
      var chosen = fit ? layout(fit, available) : null;
      var key = chosen ? chosen.columns + ":" + chosen.width : "fixed";
      if (key === current) { return; }
      current = key;
      if (view) { view.finalize(); }
      var drawn = chosen ? sized(spec, fit, chosen) : spec;
      window.vegaEmbed(el, drawn, options).then(function (result) {
        view = result.view;
        // The drawing's own width (the CSS of the page may scale an SVG down to its column).
        var marks = el.querySelector(".marks");
        var width = marks ? (parseFloat(marks.getAttribute("width")) || marks.getBoundingClientRect().width) : 0;
        var wide = chosen && width > available + 1 && chosen.width > (fit.min_width || 160);
        var narrow = chosen && width < 0.95 * available;
        if ((wide || narrow) && passes < 3) {
          passes += 1;  // too wide or too narrow: lay out again with the overhead it really has
          fit = Object.assign({}, fit, {overhead: learnedOverhead(fit, chosen, width)});
          current = null;
          render();
          return;
        }
        snapSliders(el, spec);
        var figure = el.closest(".hazardval-figure");
        if (figure) { figure.classList.add("hazardval-drawn"); }
      }).catch(function (err) {
        el.innerHTML = '<p style="color:#b00">Chart error: ' + err.message + "</p>";
        console.error(err);
      });
    }
    render();
    if (fit) {
      var timer = null;
      window.addEventListener("resize", function () {
        clearTimeout(timer);
        timer = setTimeout(function () { passes = 0; render(); }, 150);
      });
    }
  }

  window.hazardvalDraw = draw;
})();
