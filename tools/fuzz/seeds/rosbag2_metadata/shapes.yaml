a:
  b: [1, 2]
  c: "x\ty"
  d: ~
list:
- k: v
  e: {}
- 'q'
