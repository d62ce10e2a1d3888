printf "X,Y,Z,T\n0.75,0\000,-0.6,0\n" > "$1/poses.csv"
