// gim command-line program (being written by the lead; subcommands land here).
#include <cstdio>
int main() { std::puts("gim: under construction"); return 1; }
