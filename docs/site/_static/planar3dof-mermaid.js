// Draws the <pre class="mermaid"> diagrams of the page with the vendored mermaid (no network).
window.addEventListener("load", function () {
  mermaid.initialize({ startOnLoad: false, theme: "neutral", securityLevel: "strict" });
  mermaid.run({ querySelector: "pre.mermaid" }).then(function () {
    // natural size: a wide diagram scrolls in its card instead of shrinking its labels
    document.querySelectorAll("pre.mermaid svg").forEach(function (svg) {
      var box = svg.viewBox && svg.viewBox.baseVal;
      if (box && box.width) {
        svg.setAttribute("width", box.width);
        svg.style.maxWidth = "none";
      }
    });
  });
});
