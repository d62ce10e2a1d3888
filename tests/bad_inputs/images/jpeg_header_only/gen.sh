# a JPEG of only its start marker and end marker
c="$(dirname "$0")/../../common"
printf "\377\330\377\340\000\020JFIF\000\001\001\000\000\001\000\001\000\000\377\331" > "$1/view.jpg"
