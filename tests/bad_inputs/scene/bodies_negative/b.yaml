bodies:
  - name: mast
    size: [0.1, -0.1, 0.1]
