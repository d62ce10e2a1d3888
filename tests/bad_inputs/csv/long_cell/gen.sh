{ printf "X,Y,Z,T\n0.75,"; head -c 100000 /dev/zero | tr "\\0" 1; printf ",-0.6,0\n"; } > "$1/poses.csv"
