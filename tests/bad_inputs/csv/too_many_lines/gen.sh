{ echo X,Y,Z,T; yes 0.75,0,-0.6,0 | head -n 2000001; } > "$1/poses.csv"
