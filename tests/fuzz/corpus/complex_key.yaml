name: "quoted"
dimension: 2
# comment
geometry:
  boxes:
    ? a
    : {min: [0, 0], max: [1, 1]}
