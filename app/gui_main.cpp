// Placeholder until the desktop app lands.
int main() { return 0; }
