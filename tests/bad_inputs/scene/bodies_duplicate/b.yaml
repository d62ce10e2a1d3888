bodies:
  - name: mast
    size: [0.1, 0.1, 0.1]
    size: [0.2, 0.2, 0.2]
