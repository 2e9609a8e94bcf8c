from hvtfc.cli import main

main()
