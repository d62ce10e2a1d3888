# a text file named .png
c="$(dirname "$0")/../../common"
echo "not an image" > "$1/view.png"
