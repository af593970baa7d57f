// A file that .clang-format would change (Format.AMisformattedFileFailsTheCheck).
int   misformatted( int x ){return x+1;}
