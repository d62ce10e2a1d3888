%YAML:1.0
---%YAML:1.0
---
%YAML:1.0
--a: n="1.0"?>[: 1280
image_height: 960
came_matrix: !#ope
a: [[ncv-matra_matrix: !!op[enc[[[[[[[[v-[[[[[[[[[[[[[[[<?xml version="1
- 2
