# Copies the valid dataset of common/ and corrupts it: finite, assemblable joint values that put the end-effector 5 m from the workspace
exec bash "$(dirname "$0")/../../common/corrupt_dataset.sh" "$1" \
  'ls = lines("joints.csv"); c = ls[15].split(","); c[2:6] = [str(float(v) + 5) for v in c[2:6]]; ls[15] = ",".join(c); put("joints.csv", ls)'
