// The PDF supplement's layout (hazardval.book.pdf writes the content after this preamble).
// Pages: A4, 2 cm margins, running header with the short title; body 10 pt, tables 8-9 pt.
#let meta = json("meta.json")

#set document(title: meta.title, author: meta.authors)
#set page(paper: "a4", margin: (x: 2cm, top: 2.2cm, bottom: 2cm), numbering: "1",
  header: context {
    if counter(page).get().first() > 1 [
      #set text(size: 8pt, fill: luma(90))
      #meta.short_title #h(1fr) hazardval #meta.version
    ]
  })
#set text(size: 10pt, lang: "en")
#set par(justify: true, leading: 0.6em, spacing: 0.9em)
#set heading(numbering: "1.1")
#show heading.where(level: 1): it => { pagebreak(weak: true); v(0.4em); text(size: 15pt, it); v(0.3em) }
#show heading.where(level: 2): it => { v(0.3em); text(size: 11.5pt, it); v(0.1em) }
#show raw: set text(size: 0.9em)
#set table(stroke: 0.4pt + luma(170), inset: (x: 3pt, y: 2.5pt))
// Cells wrap between words, ragged: justified narrow columns spread a cell's words apart and hyphenate them.
#show table: set par(justify: false)
#show table: set text(hyphenate: false)

// A figure: its static image at the width hazardval.book.pdf.figure_size gives (one scale for
// every figure, so that their text prints alike), the number and caption below; never split.
#let item-figure(path, caption, width) = block(breakable: false, width: 100%, above: 1.2em, below: 1.4em)[
  #align(center, image(path, width: width))
  #v(0.3em)
  #set text(size: 9pt)
  #caption
]

// A table: its caption above, the table, its notes below. A table that fits on a page is never
// split: it moves whole to the next page; a longer one breaks between its rows.
#let item-table(caption, body, notes) = context {
  let content = [
    #set text(size: 9pt)
    #caption
    #v(0.2em)
    #body
    #if notes != none { v(0.2em); text(size: 8pt, notes) }
  ]
  let tall = measure(block(width: page.width - 4cm, content)).height
  block(width: 100%, above: 1.2em, below: 1.4em, breakable: tall > 0.85 * (page.height - 4.2cm), content)
}

// The title page.
#page(numbering: none, header: none)[
  #v(3cm)
  #text(size: 11pt, fill: luma(80))[Supplementary material]
  #v(0.4cm)
  #text(size: 20pt, weight: "bold")[#meta.title]
  #v(0.6cm)
  #text(size: 12pt)[#meta.authors.join(", ")]
  #v(2cm)
  #text(size: 10.5pt)[
    The reproducible companion: every figure and table recomputed by the `hazardval`
    package from the datasets of this build.
    #v(0.4cm)
    #table(columns: (auto, auto), stroke: none, inset: (x: 0pt, y: 3pt), column-gutter: 1em,
      [*Package*], [hazardval #meta.version],
      [*Commit*], [#raw(meta.commit)],
      [*Built*], [#meta.date],
      [*Datasets*], [#meta.datasets],
    )
  ]
  #v(1fr)
  #text(size: 9pt, fill: luma(80))[#meta.note]
]

#outline(depth: 2, indent: auto)
