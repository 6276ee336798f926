fn main() {
    println!("geartol: under construction");
}
